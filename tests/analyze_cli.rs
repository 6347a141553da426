//! `sbw analyze`: the JSON schema of issue 4 §5, the sweeps, and the
//! calibrated `chugh2018` preset (validates; every discrete loop stable).

mod cli_support;

use cli_support::output as sbw;
use sbw::analysis::loops::{closed_loop, Loop, LoopSpec};
use sbw::analysis::{Arm, Domain};
use sbw::core::params::Params;
use serde_json::Value;

fn tmp(name: &str) -> std::path::PathBuf {
    cli_support::scratch("analyze", name)
}

fn check_json(preset: &str) -> Value {
    let o = sbw(&["analyze", "--preset", preset, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    for k in [
        "j_s", "b_s", "c_tb", "k_tb", "j_mot", "b_mot", "j_arm", "c_arm", "k_arm",
    ] {
        assert!(v["params"][k].is_f64(), "params.{k}");
    }
    assert_eq!(v["reference"]["num"].as_array().unwrap().len(), 3);
    assert_eq!(v["reference"]["den"].as_array().unwrap().len(), 5);
    assert!(v["reference"]["omega_f"].is_f64() && v["reference"]["d_f"].is_f64());
    assert_eq!(v["ts"].as_f64(), Some(0.001));
    for k in ["kp", "ki"] {
        assert!(v["gains"]["torque"][k].is_f64());
    }
    for k in ["kp", "kd", "ki", "kd2"] {
        assert!(v["gains"]["position"][k].is_f64());
    }
    let loops = v["loops"].as_array().unwrap();
    assert_eq!(loops.len(), 30);
    for name in ["L_O", "L_in_M", "L_o_M", "L_in_theta", "L_o_theta"] {
        for arm in ["none", "rigid"] {
            for (dom, d) in [("continuous", 0), ("discrete", 0), ("discrete", 1)] {
                let l = loops
                    .iter()
                    .find(|l| {
                        l["name"] == name
                            && l["arm"] == arm
                            && l["domain"] == dom
                            && l["delay_samples"] == d
                    })
                    .unwrap_or_else(|| panic!("{name} {arm} {dom} {d}"));
                assert!(l["stable"].is_boolean());
                if l["stable"] == true {
                    assert!(
                        l["pm_deg"].as_f64().is_some_and(f64::is_finite),
                        "{name} {arm} {dom} {d}"
                    );
                    assert!(l["crossover_hz"].as_f64().is_some_and(|x| x > 0.0));
                }
                for k in ["gm_upper_db", "gm_lower_db"] {
                    assert!(l[k].is_null() || l[k].as_f64().is_some_and(f64::is_finite));
                }
                for c in l["crossings"].as_array().unwrap() {
                    assert!(c["hz"].as_f64().is_some_and(f64::is_finite));
                    assert!(c["pm_deg"].as_f64().is_some_and(f64::is_finite));
                }
            }
        }
    }
    let bw = v["bandwidth_hz"].as_array().unwrap();
    assert_eq!(bw.len(), 4);
    for b in bw {
        assert!(b["controller"] == "torque" || b["controller"] == "position");
        assert!(b["value"].as_f64().is_some_and(|x| x > 0.0));
    }
    let t = v["targets"].as_array().unwrap();
    for id in ["R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8"] {
        let r = t
            .iter()
            .find(|r| r["id"] == id)
            .unwrap_or_else(|| panic!("{id}"));
        assert!(r["paper"].is_string() && r["reproduced"].is_string() && r["met"].is_boolean());
    }
    v
}

#[test]
fn json_follows_the_schema() {
    let v = check_json("chugh2018");
    // The calibrated design: every continuous and discrete-d0 loop stable.
    for l in v["loops"].as_array().unwrap() {
        if l["delay_samples"] == 0 {
            assert_eq!(l["stable"], true, "{l}");
        }
    }
    check_json("start");
}

#[test]
fn tables_print_and_markdown_is_written() {
    let md = tmp("reproduction.md");
    let o = sbw(&[
        "analyze",
        "--preset",
        "chugh2018",
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    for s in ["L_O", "L_in_theta", "discrete d1", "R1", "R7", "torque"] {
        assert!(out.contains(s), "{s}");
    }
    let m = std::fs::read_to_string(&md).unwrap();
    assert!(m.contains(
        "| target | paper | criterion | tolerance | reproduced | status | not met (residuals) |"
    ));
    assert!(m.contains("Tolerance rule"));
    // chugh2018's sampled loop with one sample of delay is unstable: R10
    // cannot read "met".
    let r10 = m
        .lines()
        .find(|l| l.starts_with("| R10 |"))
        .expect("R10 row");
    assert!(
        r10.contains("partly met") && r10.contains("UNSTABLE"),
        "{r10}"
    );
    assert!(m.contains("GENERATED"));
}

#[test]
fn chugh2018_preset_validates_and_every_discrete_d0_loop_is_stable() {
    let p = Params::preset("chugh2018").expect("preset");
    p.validate().unwrap();
    for arm in Arm::ALL {
        for l in Loop::ALL {
            for dom in [Domain::Continuous, Domain::Discrete] {
                let t = closed_loop(&p, &LoopSpec::new(l, arm, dom, 0)).unwrap();
                assert!(t.is_stable().unwrap(), "{l} {arm} {dom}");
            }
        }
    }
}

fn csv(sweep: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let f = tmp(&format!("{sweep}.csv"));
    let o = sbw(&[
        "analyze",
        "--preset",
        "chugh2018",
        "--sweep",
        sweep,
        "--out",
        f.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = std::fs::read_to_string(&f).unwrap();
    let mut lines = s.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    for r in &rows {
        assert_eq!(r.len(), head.len());
    }
    (head, rows)
}

fn f(s: &str) -> f64 {
    s.parse().unwrap()
}

#[test]
fn sweeps_have_the_expected_columns_and_rows() {
    let (h, r) = csv("fig4b");
    assert_eq!(h, ["j_arm", "torque_bw_hz", "position_bw_hz"]);
    assert_eq!(r.len(), 31);
    // Position bandwidth falls with J_arm far more than torque bandwidth.
    let (t0, t1) = (f(&r[0][1]), f(&r[30][1]));
    let (p0, p1) = (f(&r[0][2]), f(&r[30][2]));
    assert!(p0 - p1 > (t0 - t1).abs(), "{t0} {t1} {p0} {p1}");

    let (h, r) = csv("fig4c");
    assert_eq!(h.len(), 7);
    assert_eq!(h[0], "c_arm");
    assert!(h.contains(&"torque_pm_rigid_deg".to_string()));
    assert_eq!(r.len(), 21);

    let (h, r) = csv("fig5");
    assert_eq!(
        h,
        [
            "kp",
            "kd",
            "bw_none_hz",
            "bw_rigid_hz",
            "pm_none_deg",
            "pm_rigid_deg"
        ]
    );
    assert_eq!(r.len(), 100);

    let (h, r) = csv("fig6");
    assert_eq!(h.len(), 12);
    assert_eq!(h[1], "controller");
    assert_eq!(r.len(), 3 * 121);
    for c in ["open_loop", "torque", "position"] {
        assert_eq!(r.iter().filter(|x| x[1] == c).count(), 121);
    }
}

#[test]
fn errors_are_one_line_not_panics() {
    let o = sbw(&["analyze", "--preset", "nope"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.starts_with("error: unknown preset"), "{e}");
    let o = sbw(&["analyze", "--sweep", "fig4b"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("error:"));
}
