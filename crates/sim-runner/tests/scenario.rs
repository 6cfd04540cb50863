//! Scenario loading: defaults and every kind of bad input, each naming its field.

use sim_runner::Scenario;
use sim_runner::scenario::{Integrator, ScenarioError};

fn paper_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.json"
    ))
    .unwrap()
}

/// The paper scenario with `edit` applied to its JSON tree.
fn edited(edit: impl FnOnce(&mut serde_json::Value)) -> Result<Scenario, ScenarioError> {
    let mut v: serde_json::Value = serde_json::from_str(&paper_text()).unwrap();
    edit(&mut v);
    Scenario::from_json_str(&v.to_string())
}

fn err_text(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    edited(edit).expect_err("must be rejected").to_string()
}

#[test]
fn paper_loads_as_written() {
    let s = Scenario::from_json_str(&paper_text()).unwrap();
    assert_eq!(s.n(), 3);
    assert_eq!(s.rho(), vec![1.0, 0.8, 0.6]);
    assert_eq!(s.sim.integrator, Integrator::Rk4);
    assert_eq!(s.steps(), 150_000);
    assert!(s.faults.controller_knows);
}

#[test]
fn defaults_fill_omitted_sections() {
    let s = edited(|v| {
        let o = v.as_object_mut().unwrap();
        for k in ["disturbance", "faults", "observer", "synthesis", "sim"] {
            o.remove(k);
        }
    })
    .unwrap();
    assert_eq!(s.observer.l_b, 3e4);
    assert_eq!(s.observer.c, 2e4);
    assert_eq!(s.observer.delta, 50.0);
    assert_eq!(s.observer.predictor_gain, 20.0);
    assert_eq!(s.sim.dt_s, 1e-3);
    assert!(s.sim.feedforward_accel);
    assert_eq!(s.faults.rho, Some(vec![1.0; 3]));
    assert_eq!(
        s.disturbance,
        sim_runner::disturbance::DisturbanceParams::None
    );
    // A partly given section keeps the other defaults.
    let s = edited(|v| v["observer"] = serde_json::json!({"c": 1000})).unwrap();
    assert_eq!((s.observer.c, s.observer.l_b), (1000.0, 3e4));
    let s = edited(|v| {
        v["disturbance"].as_object_mut().unwrap().remove("r");
    })
    .unwrap();
    assert!(
        matches!(s.disturbance, sim_runner::disturbance::DisturbanceParams::PaperSine { r, .. } if r == 0.5)
    );
}

#[test]
fn malformed_json_gives_line_and_column() {
    let e = Scenario::from_json_str("{\n  \"name\": \"x\",\n  \"train\": { oops }\n}").unwrap_err();
    assert!(matches!(e, ScenarioError::Syntax { line: 3, .. }), "{e}");
    assert!(e.to_string().contains("line 3"), "{e}");
    let e =
        Scenario::from_json_str(&paper_text().replace("\"davis_a\": 2.031", "\"davis_a\": 1e999"))
            .unwrap_err();
    assert!(e.to_string().contains("line"), "{e}");
}

#[test]
fn unknown_fields_are_named() {
    let t = err_text(|v| v["bogus"] = 1.into());
    assert!(t.starts_with("bogus"), "{t}");
    let t = err_text(|v| v["sim"]["dt"] = 0.001.into());
    assert!(t.starts_with("sim:") && t.contains("`dt`"), "{t}");
    let t = err_text(|v| v["disturbance"]["wobble"] = 1.into());
    assert!(t.starts_with("disturbance:") && t.contains("wobble"), "{t}");
    let t = err_text(|v| v["train"]["mass"] = 1.into());
    assert!(t.starts_with("train:") && t.contains("mass"), "{t}");
    let t = err_text(|v| v["disturbance"]["kind"] = "earthquake".into());
    assert!(
        t.starts_with("disturbance:") && t.contains("earthquake"),
        "{t}"
    );
}

#[test]
fn missing_fields_are_named() {
    let t = err_text(|v| {
        v.as_object_mut().unwrap().remove("train");
    });
    assert!(t.starts_with("train"), "{t}");
    let t = err_text(|v| {
        v["train"].as_object_mut().unwrap().remove("davis_a");
    });
    assert!(t.starts_with("train:") && t.contains("davis_a"), "{t}");
    let t = err_text(|v| {
        v["disturbance"].as_object_mut().unwrap().remove("t_on_s");
    });
    assert!(t.starts_with("disturbance:") && t.contains("t_on_s"), "{t}");
    let t = err_text(|v| v["sim"]["dt_s"] = "fast".into());
    assert!(t.starts_with("sim:") && t.contains("line"), "{t}");
}

#[test]
fn rho_checks() {
    let t = err_text(|v| v["faults"]["rho"] = serde_json::json!([1.0, 0.8]));
    assert!(t.starts_with("faults.rho") && t.contains("3"), "{t}");
    let t = err_text(|v| v["faults"]["rho"] = serde_json::json!([1.0, 0.0, 0.6]));
    assert!(t.starts_with("faults.rho[1]"), "{t}");
    let t = err_text(|v| v["faults"]["rho"] = serde_json::json!([1.0, 0.8, 1.5]));
    assert!(
        t.starts_with("faults.rho[2]") && t.contains("(0, 1]"),
        "{t}"
    );
}

#[test]
fn gain_shape_checks() {
    let t = err_text(|v| {
        v["synthesis"]["K"] = serde_json::json!([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]])
    });
    assert!(t.starts_with("synthesis.K ="), "{t}");
    let t = err_text(|v| {
        v["synthesis"]["K"] = serde_json::json!([[0, 0, 0, 0, 0, 0], [0, 0, 0], [0, 0, 0, 0, 0, 0]])
    });
    assert!(t.starts_with("synthesis.K[1]"), "{t}");
    let ok = edited(|v| {
        v["synthesis"]["K"] =
            serde_json::json!([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]])
    });
    assert!(ok.is_ok());
}

#[test]
fn time_step_checks() {
    for dt in [0.0, -1e-3] {
        let t = err_text(|v| v["sim"]["dt_s"] = dt.into());
        assert!(t.starts_with("sim.dt_s"), "{t}");
    }
    let t = err_text(|v| v["sim"]["dt_s"] = 151.0.into());
    assert!(t.starts_with("sim.dt_s") && t.contains("duration"), "{t}");
    let t = err_text(|v| v["sim"]["dt_s"] = 1e-7.into());
    assert!(t.starts_with("sim.dt_s") && t.contains("1e8"), "{t}");
    let t = err_text(|v| v["sim"]["integrator"] = "euler".into());
    assert!(t.starts_with("sim:") && t.contains("euler"), "{t}");
}

#[test]
fn other_ranges() {
    let t = err_text(|v| v["profile"]["accel_mps2"] = 0.1.into());
    assert!(
        t.contains("profile") && t.contains("cannot be reached"),
        "{t}"
    );
    let t = err_text(|v| v["observer"]["delta"] = 0.into());
    assert!(t.starts_with("observer.delta"), "{t}");
    let t = err_text(|v| v["observer"]["c"] = (-1).into());
    assert!(t.starts_with("observer.c"), "{t}");
    let t = err_text(|v| v["disturbance"]["r"] = 2.into());
    assert!(t.starts_with("disturbance.r"), "{t}");
    let t = err_text(|v| v["disturbance"]["t_off_s"] = 10.into());
    assert!(t.starts_with("disturbance.t_off_s"), "{t}");
    let t = err_text(|v| v["train"]["masses_kg"][1] = (-5).into());
    assert!(t.starts_with("train.masses_kg[1]"), "{t}");
    let t = err_text(|v| v["synthesis"]["margin"] = (-1).into());
    assert!(t.starts_with("synthesis.margin"), "{t}");
    let t = err_text(|v| v["name"] = "".into());
    assert!(t.starts_with("name"), "{t}");
}

#[test]
fn load_names_the_path() {
    let e = Scenario::load("/nonexistent/scenario.json".as_ref()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/scenario.json"), "{e}");
}

#[test]
fn example_scenarios_load() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "json") {
            Scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            count += 1;
        }
    }
    assert!(count >= 2);
}
