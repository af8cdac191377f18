//! A failing output stops the run with a typed error saying what failed.

use std::io;

use binc_proto::SimTime;
use binc_sim::config::ScenarioKind;
use binc_sim::engine::{PacketTap, TxRecord};
use binc_sim::metrics::Sample;
use binc_sim::{InitialState, Observer, SimError, Simulation, Snapshot};

mod common;
use common::beacons;

fn small() -> Simulation {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = 10;
    cfg.sim.duration_s = 5.0;
    let init = InitialState::from_config(&cfg).unwrap();
    Simulation::new(cfg, init)
}

/// Fails the sample at `fail_at` s.
struct FailingObserver {
    fail_at: f64,
}

impl Observer for FailingObserver {
    fn sample(&mut self, s: &Sample) -> Result<(), SimError> {
        if s.time_s >= self.fail_at {
            return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full").into());
        }
        Ok(())
    }
    fn snapshot(&mut self, _: &Snapshot<'_>) -> Result<(), SimError> {
        Ok(())
    }
}

/// Fails on the third frame.
struct FailingTap(u32);

impl PacketTap for FailingTap {
    fn frame(&mut self, _: &TxRecord<'_>) -> Result<(), SimError> {
        self.0 += 1;
        if self.0 == 3 {
            return Err(SimError::Tap { path: Some("cap.pcap".into()), source: io::Error::other("broken pipe") });
        }
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<(), SimError> {
        Ok(())
    }
}

#[test]
fn an_observer_error_stops_the_run_where_it_happened() {
    let mut sim = small();
    let err = sim.run(&mut FailingObserver { fail_at: 2.0 }, |_| {}).unwrap_err();
    assert!(matches!(&err, SimError::Io { source, .. } if source.kind() == io::ErrorKind::StorageFull), "{err:?}");
    assert_eq!(sim.now(), SimTime(2_000_000));
    assert!(!sim.finished());
}

#[test]
fn a_tap_error_ends_the_step_and_is_reported_once() {
    let mut sim = small();
    sim.set_packet_tap(Box::new(FailingTap(0)));
    let err = sim.run(&mut binc_sim::NullObserver, |_| {}).unwrap_err();
    assert_eq!(err.to_string(), "packet capture cap.pcap: broken pipe");
    // The frames after the failing one were still simulated; the run goes
    // on if the caller wants it to.
    sim.run(&mut binc_sim::NullObserver, |_| {}).unwrap();
    assert!(sim.finished());
}
