//! The FMI functions called as an importer calls them (through the C ABI, in process): the
//! state machine, refused calls, reset, and the commands against the project's run.

use std::ffi::{CString, c_char, c_void};
use std::path::{Path, PathBuf};

use dobc_fmu::fmi3::*;
use dobc_fmu::layout::{Layout, Var};
use dobc_fmu::resources::{CONTROLLER_FILE, ControllerFile, SCENARIO_FILE};
use sim_runner::{Prepared, RunSpec, Scenario, StrategyKind, TraceRecorder, prepare};

const OK: i32 = 0;
const ERROR: i32 = 3;

struct Export {
    dir: PathBuf,
    token: String,
    prepared: Prepared,
}

/// metro-b6's resources in a fresh directory.
fn export(tag: &str, strategy: StrategyKind) -> Export {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/metro-b6.json");
    let text = std::fs::read_to_string(path).unwrap();
    let prepared = prepare(&Scenario::from_json_str(&text).unwrap()).unwrap();
    let c = ControllerFile::new(&text, &prepared, strategy);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("abi-{tag}/resources"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(SCENARIO_FILE), &text).unwrap();
    std::fs::write(
        dir.join(CONTROLLER_FILE),
        serde_json::to_string(&c).unwrap(),
    )
    .unwrap();
    Export {
        dir,
        token: c.instantiation_token,
        prepared,
    }
}

fn instantiate(dir: &Path, token: &str) -> *mut c_void {
    let name = CString::new("test").unwrap();
    let token = CString::new(token).unwrap();
    let res = CString::new(format!("{}/", dir.display())).unwrap();
    // SAFETY: valid strings; no callbacks.
    unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            res.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            std::ptr::null(),
        )
    }
}

fn get(i: *mut c_void, vrs: &[u32]) -> (i32, Vec<f64>) {
    let mut v = vec![f64::NAN; vrs.len()];
    // SAFETY: arrays of the given lengths.
    let s = unsafe { fmi3GetFloat64(i, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
    (s, v)
}

fn set(i: *mut c_void, vrs: &[u32], v: &[f64]) -> i32 {
    // SAFETY: arrays of the given lengths.
    unsafe { fmi3SetFloat64(i, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()) }
}

fn step(i: *mut c_void, t: f64, h: f64) -> i32 {
    let (mut a, mut b, mut c, mut last) = (true, true, true, 0.0);
    // SAFETY: writable out-arguments.
    unsafe { fmi3DoStep(i, t, h, false, &mut a, &mut b, &mut c, &mut last) }
}

#[test]
fn version_null_instances_and_wrong_tokens() {
    // SAFETY: a static string.
    let v = unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) };
    assert_eq!(v.to_str().unwrap(), "3.0");
    let null = std::ptr::null_mut();
    // SAFETY: null instances are refused, not dereferenced.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(null, false, 0.0, 0.0, false, 0.0),
            ERROR
        );
        assert_eq!(
            fmi3DoStep(
                null, 0.0, 0.02, false, &mut false, &mut false, &mut false, &mut 0.0
            ),
            ERROR
        );
        fmi3FreeInstance(null);
    }
    let e = export("token", StrategyKind::IdobcRobust);
    assert!(instantiate(&e.dir, "{not-this-one}").is_null());
    assert!(instantiate(&e.dir.join("missing"), &e.token).is_null());
    let name = CString::new("x").unwrap();
    let nul: *const c_char = std::ptr::null();
    let i = fmi3InstantiateModelExchange(
        name.as_ptr(),
        nul,
        nul,
        false,
        false,
        std::ptr::null_mut(),
        None,
    );
    assert!(i.is_null());
}

#[test]
fn refused_calls_leave_the_instance_usable_and_reset_replays() {
    let e = export("states", StrategyKind::IdobcRobust);
    let p = &e.prepared;
    let l = Layout::new(3, 6, false);
    let i = instantiate(&e.dir, &e.token);
    assert!(!i.is_null());
    let u: Vec<u32> = (0..3).map(|k| l.vr(Var::Command(k))).collect();
    let inputs: Vec<u32> = (0..3)
        .map(|k| l.vr(Var::PositionIn(k)))
        .chain((0..3).map(|k| l.vr(Var::SpeedIn(k))))
        .collect();
    // Outputs before initialization, a step before Step Mode, a non-input set, unknown and
    // mismatched references: refused.
    assert_eq!(get(i, &u).0, ERROR);
    assert_eq!(step(i, 0.0, 0.02), ERROR);
    assert_eq!(set(i, &u, &[0.0; 3]), ERROR);
    assert_eq!(get(i, &[l.count() as u32]).0, ERROR);
    // SAFETY: a count that does not match is refused before the arrays are read.
    let s = unsafe { fmi3SetFloat64(i, inputs.as_ptr(), inputs.len(), [0.0; 2].as_ptr(), 2) };
    assert_eq!(s, ERROR);
    // Constants: the gain and the period as exported.
    let (s, k) = get(i, &[l.vr(Var::Gain(2, 5)), l.vr(Var::Period)]);
    assert_eq!(s, OK);
    assert_eq!(k[0].to_bits(), p.gain()[2 * 6 + 5].to_bits());
    assert_eq!(k[1], 0.02);
    // Unsupported functions and other types.
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi3EnterEventMode(i), ERROR);
        assert_eq!(
            fmi3GetInt32(i, std::ptr::null(), 0, std::ptr::null_mut(), 0),
            OK
        );
        assert_eq!(
            fmi3GetInt32(i, [1u32].as_ptr(), 1, [0i32].as_mut_ptr(), 1),
            ERROR
        );
    }

    // The project's run, replayed twice with a reset in between.
    let mut rec = TraceRecorder::new(usize::MAX).with_controller_samples();
    p.run(&RunSpec::new(StrategyKind::IdobcRobust), Some(&mut rec));
    let c = rec.take().controller.unwrap();
    for round in 0..2 {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0),
                OK
            );
        }
        for k in 0..500 {
            let row = k * 3..(k + 1) * 3;
            let x: Vec<f64> = c.x_m[row.clone()]
                .iter()
                .chain(&c.v_m[row.clone()])
                .copied()
                .collect();
            assert_eq!(set(i, &inputs, &x), OK);
            if k == 0 {
                // SAFETY: a live instance.
                assert_eq!(unsafe { fmi3ExitInitializationMode(i) }, OK);
            }
            let (s, got) = get(i, &u);
            assert_eq!(s, OK);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&c.u[row]), "round {round}, sample {k}");
            assert_eq!(
                step(i, k as f64 * 0.02, 0.021),
                ERROR,
                "a wrong step is refused"
            );
            assert_eq!(
                step(i, (k + 1) as f64 * 0.02, 0.02),
                ERROR,
                "a wrong time is refused"
            );
            assert_eq!(step(i, k as f64 * 0.02, 0.02), OK);
        }
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi3Terminate(i), OK);
            assert_eq!(fmi3Reset(i), OK);
        }
    }
    // SAFETY: freed once.
    unsafe { fmi3FreeInstance(i) };
}
