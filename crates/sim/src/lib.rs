//! The binc simulator: a swarm of point-mass UAVs with two radio channels,
//! driven by a deterministic event engine. Nodes know each other only
//! through the bytes their protocols exchange.

pub mod bench;
pub mod clusters;
pub mod config;
pub mod engine;
pub mod event;
pub mod grid;
pub mod link_graph;
pub mod memory;
pub mod metrics;
pub mod network;
pub mod output;
pub mod pcap;
pub mod radio;
pub mod recovery;
pub mod rng;
pub mod scenario;
pub mod summary;
pub mod traffic;

pub use config::{Config, ConfigError, Overrides};
pub use engine::{NodeState, NullObserver, Observer, SimError, Simulation, Snapshot};
pub use scenario::InitialState;
pub use summary::Summary;
