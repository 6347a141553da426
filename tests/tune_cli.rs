//! `sbw tune`: exit codes, the JSON form, and the TOML round trip
//! (`sbw tune --out t.toml`, then `sbw analyze --params t.toml --json`
//! shows the requested phase margin and bandwidth).

mod cli_support;

use cli_support::output as sbw;
use serde_json::Value;

fn tmp(name: &str) -> std::path::PathBuf {
    cli_support::scratch("tune", name)
}

fn json(o: &std::process::Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&o.stdout));
    })
}

/// The analyze JSON's loop entry.
fn analyze_loop<'a>(v: &'a Value, name: &str, arm: &str) -> &'a Value {
    v["loops"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| {
            l["name"] == name
                && l["arm"] == arm
                && l["domain"] == "continuous"
                && l["delay_samples"] == 0
        })
        .unwrap()
}

fn analyze_bw(v: &Value, controller: &str, arm: &str) -> f64 {
    v["bandwidth_hz"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["controller"] == controller && b["arm"] == arm)
        .unwrap()["value"]
        .as_f64()
        .unwrap()
}

#[test]
fn tuned_toml_round_trips_through_analyze() {
    for (preset, controller, inner, pm, bw) in [
        ("chugh2018", "torque", "L_in_M", 40.0, 11.0),
        ("start", "position", "L_in_theta", 45.0, 4.0),
    ] {
        let out = tmp(&format!("{preset}-{controller}.toml"));
        let o = sbw(&[
            "tune",
            "--controller",
            controller,
            "--preset",
            preset,
            "--pm",
            &pm.to_string(),
            "--bandwidth",
            &bw.to_string(),
            "--json",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let t = json(&o);
        assert_eq!(t["status"], "tuned");
        assert_eq!(t["controller"], controller);
        assert_eq!(t["request"]["pm_deg"].as_f64(), Some(pm));
        let d = &t["design"];
        let worst_pm = d["worst_pm_deg"].as_f64().unwrap();
        let worst_bw = d["worst_bandwidth_hz"].as_f64().unwrap();
        assert!((worst_pm - pm).abs() <= 0.5, "{worst_pm}");
        assert!((worst_bw / bw - 1.0).abs() <= 0.01, "{worst_bw}");
        assert_eq!(d["all_stable"], true);
        assert_eq!(d["cases"].as_array().unwrap().len(), 4);
        // The worst case per tune's JSON sits at an end of the J_arm grid,
        // which is what `sbw analyze` evaluates (arm none / rigid).
        let cases = d["cases"].as_array().unwrap();
        let j_max = cases.last().unwrap()["j_arm"].as_f64().unwrap();
        let arm_of = |j: f64| if j == 0.0 { "none" } else { "rigid" };
        let j_pm = d["worst_pm_j_arm"].as_f64().unwrap();
        let j_bw = d["worst_bandwidth_j_arm"].as_f64().unwrap();
        assert!(j_pm == 0.0 || j_pm == j_max, "{j_pm}");
        assert!(j_bw == 0.0 || j_bw == j_max, "{j_bw}");

        // The TOML loads and analyze reports the requested numbers.
        let a = sbw(&["analyze", "--params", out.to_str().unwrap(), "--json"]);
        assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
        let v = json(&a);
        let got_pm = analyze_loop(&v, inner, arm_of(j_pm))["pm_deg"]
            .as_f64()
            .unwrap();
        assert!((got_pm - worst_pm).abs() < 1e-9, "{got_pm} vs {worst_pm}");
        assert!((got_pm - pm).abs() <= 0.5, "{got_pm}");
        for arm in ["none", "rigid"] {
            let l = analyze_loop(&v, inner, arm);
            assert_eq!(l["stable"], true);
            assert!(l["pm_deg"].as_f64().unwrap() >= pm - 0.5);
            assert!(analyze_bw(&v, controller, arm) >= 0.99 * bw);
        }
        let got_bw = analyze_bw(&v, controller, arm_of(j_bw));
        assert!((got_bw / bw - 1.0).abs() <= 0.01, "{got_bw}");
        // The gains in the file are the JSON's.
        let g = &v["gains"][controller];
        for (k, x) in d["gains"].as_object().unwrap() {
            assert_eq!(g[k].as_f64(), x.as_f64(), "{k}");
        }
    }
}

#[test]
fn infeasible_exits_2_with_the_closest_design() {
    let out = tmp("never.toml");
    let o = sbw(&[
        "tune",
        "--controller",
        "torque",
        "--bandwidth",
        "200",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let t = json(&o);
    assert_eq!(t["status"], "infeasible");
    assert!(t["reason"].as_str().unwrap().contains("out of reach"));
    assert_eq!(t["design"]["all_stable"], true);
    assert!(t["design"]["worst_bandwidth_hz"].as_f64().unwrap() < 200.0);
    assert!(
        !out.exists(),
        "nothing is written for an infeasible request"
    );
    // The text form says so too.
    let o = sbw(&["tune", "--controller", "torque", "--bandwidth", "200"]);
    assert_eq!(o.status.code(), Some(2));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("INFEASIBLE") && s.contains("Closest reachable design"),
        "{s}"
    );
    assert!(s.contains("L_in_M") && s.contains("J_arm"), "{s}");
}

#[test]
fn bad_requests_exit_1_with_a_message() {
    for (args, msg) in [
        (
            vec!["tune", "--controller", "torque", "--pm", "95"],
            "`pm_deg` must lie in (0, 90) degrees",
        ),
        (
            vec!["tune", "--controller", "torque", "--bandwidth=-3"],
            "`bandwidth_hz` must be > 0",
        ),
        (
            vec!["tune", "--controller", "position", "--delay", "1"],
            "--delay needs --domain discrete",
        ),
        (
            vec!["tune", "--controller", "torque", "--ki-fraction", "0.3"],
            "apply to --controller position",
        ),
        (
            vec!["tune", "--controller", "torque", "--preset", "nope"],
            "unknown preset `nope`",
        ),
    ] {
        let o = sbw(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.starts_with("error: ") && e.contains(msg), "{args:?}: {e}");
    }
}
