//! The step loop allocates nothing: a run's allocation count does not grow with its length.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use sim_runner::{RunSpec, Scenario, StrategyKind, prepare};

struct Counting;

thread_local! {
    // Per thread: the test harness allocates on its own threads meanwhile.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

fn bump() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn scenario(duration: f64, distance: f64) -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["profile"] = serde_json::json!({"kind": "trapezoid", "distance_m": distance, "duration_s": duration, "accel_mps2": 0.8});
    v["disturbance"]["t_on_s"] = 10.into();
    v["disturbance"]["t_off_s"] = 20.into();
    v["synthesis"]["K"] = serde_json::json!([
        [-1.6e5, 5.8e4, -3.1e3, -2.0e5, 1.7e4, 5.3e3],
        [-1.2e4, -1.3e5, -7.2e3, -1.1e4, -2.2e5, 6.6e3],
        [-87.0, -7.2e4, -1.2e5, -1.3e3, -1.2e4, -2.8e5]
    ]);
    Scenario::from_json_str(&v.to_string()).unwrap()
}

#[test]
fn run_allocations_do_not_depend_on_length() {
    let short = prepare(&scenario(40.0, 300.0)).unwrap();
    let long = prepare(&scenario(80.0, 700.0)).unwrap();
    for k in StrategyKind::ALL {
        for integ in ["rk4", "dopri5"] {
            let count = |p: &sim_runner::Prepared| {
                let before = allocs();
                let out = p.run(&RunSpec::new(k), None);
                let n = allocs() - before;
                assert!(out.diverged_at_s.is_none());
                (n, out.metrics.samples)
            };
            if integ == "dopri5" {
                let mut a = short.scenario().clone();
                a.sim.integrator = sim_runner::scenario::Integrator::Dopri5;
                let mut b = long.scenario().clone();
                b.sim.integrator = sim_runner::scenario::Integrator::Dopri5;
                let (na, sa) = count(&prepare(&a).unwrap());
                let (nb, sb) = count(&prepare(&b).unwrap());
                assert!(sb > sa);
                assert_eq!(na, nb, "{k} {integ}");
            } else {
                let (na, sa) = count(&short);
                let (nb, sb) = count(&long);
                assert!(sb > sa);
                assert_eq!(na, nb, "{k} {integ}: {na} vs {nb} allocations");
                assert!(na < 64, "{k}: {na} allocations per run");
            }
        }
    }
}

/// The sampled controller with noisy and tachometer sensors (or the odometry estimator),
/// limits, lag and dead time: its step loop allocates nothing either.
#[test]
fn sampled_run_allocations_do_not_depend_on_length() {
    let noisy = serde_json::json!({
        "speed": {"kind": "noisy", "noise_std_mps": 0.01, "quantum_mps": 0.001},
        "position": {"kind": "tachometer", "wheel_diameter_m": 0.84, "pulses_per_rev": 200}
    });
    let odometry = serde_json::json!({"odometry": {
        "wheel_diameter_m": 0.84, "pulses_per_rev": 200, "timer_resolution_s": 1e-6}});
    for sensors in [noisy, odometry] {
        sampled_allocations(&sensors);
    }
}

fn sampled_allocations(sensors: &serde_json::Value) {
    let deployed = |duration, distance| {
        let mut v = serde_json::to_value(scenario(duration, distance)).unwrap();
        v["controller"] = serde_json::json!({"period_s": 0.01, "delay_samples": 2});
        v["sensors"] = sensors.clone();
        v["actuators"] = serde_json::json!({
            "max_traction_n": 6e5, "max_power_w": 1e7, "max_brake_n": 6e5,
            "rate_n_per_s": 1e6, "time_constant_s": 0.2, "delay_s": 0.05
        });
        prepare(&Scenario::from_json_str(&v.to_string()).unwrap()).unwrap()
    };
    let (short, long) = (deployed(40.0, 300.0), deployed(80.0, 700.0));
    for k in StrategyKind::ALL {
        let count = |p: &sim_runner::Prepared| {
            let before = allocs();
            let out = p.run(&RunSpec::new(k), None);
            let n = allocs() - before;
            assert!(out.diverged_at_s.is_none(), "{k}");
            assert!(out.metrics.deployment.is_some());
            (n, out.metrics.samples)
        };
        let (na, sa) = count(&short);
        let (nb, sb) = count(&long);
        assert!(sb > sa);
        assert_eq!(na, nb, "{k} sampled ({sensors}): {na} vs {nb} allocations");
        assert!(na < 128, "{k}: {na} allocations per run");
    }
}
