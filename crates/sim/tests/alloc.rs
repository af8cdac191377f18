//! The step itself allocates nothing once the run is warm: the spatial
//! grids and scratch buffers are reused from step to step.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use binc_proto::{Kinematics, NeighbourTable, Outgoing, Protocol, ProtocolStats, Received, SimTime};
use binc_sim::config::{Mobility, ScenarioKind};
use binc_sim::{Config, InitialState, NullObserver, Simulation};
use glam::DVec2;

/// Counts the allocations made by the current thread while enabled.
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.with(|a| a.set(a.get() + 1));
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Says nothing, hears nothing.
struct Silent(NeighbourTable);

impl Protocol for Silent {
    fn on_timer(&mut self, _: SimTime, _: &Kinematics, _: &mut Vec<Outgoing>) {}
    fn on_receive(&mut self, _: SimTime, _: Received<'_>, _: &Kinematics, _: &mut Vec<Outgoing>) {}
    fn poll_at(&self) -> SimTime {
        SimTime::NEVER
    }
    fn neighbours(&self) -> &NeighbourTable {
        &self.0
    }
    fn stats(&self) -> ProtocolStats {
        ProtocolStats::default()
    }
}

#[test]
fn steps_between_samples_do_not_allocate() {
    let mut cfg = Config::builtin(ScenarioKind::Straight);
    let n = 64;
    cfg.swarm.n = n as u32;
    cfg.swarm.mobility = Mobility::Static;
    cfg.swarm.safety_distance_m = 5.0;
    cfg.sim.dt_s = 0.1;
    cfg.sim.duration_s = 100.0;
    cfg.output.sample_interval_s = 50.0;
    cfg.output.trajectory_interval_s = 0.0;
    cfg.traffic.flows = 0;
    // A 8 x 8 lattice, 3 m apart: every node has close neighbours.
    let positions: Vec<DVec2> = (0..n).map(|i| DVec2::new(3.0 * (i % 8) as f64, 3.0 * (i / 8) as f64)).collect();
    let init = InitialState { velocities: vec![DVec2::ZERO; n], positions };
    let protos = (0..n).map(|_| Box::new(Silent(NeighbourTable::new())) as Box<dyn Protocol>).collect();
    let mut sim = Simulation::with_protocols(cfg, init, protos);
    // Warm up: the first step sizes every buffer.
    for _ in 0..5 {
        sim.step_once(&mut NullObserver).unwrap();
    }
    COUNTING.with(|c| c.set(true));
    for _ in 0..100 {
        sim.step_once(&mut NullObserver).unwrap();
    }
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCS.with(Cell::get), 0, "allocations in 100 steps without a sample");
    assert!(sim.summary(0.0).collisions > 0, "the lattice has close pairs");
}
