//! MCAP and CSV logs read back: counts, times, values, metadata.

use sbw_can::log::{Channel, Log, LogError};

const CHANNELS: [Channel; 2] = [
    Channel::new("/measurement", &["theta_mot", "m_tb"]),
    Channel::new("/command", &["m_mot"]),
];

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sbw-log-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_run(path: &std::path::Path, n: usize) {
    let mut log = Log::create(
        path,
        &CHANNELS,
        &[("controller", "torque".into()), ("seed", "7".into())],
    )
    .unwrap();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        log.write(t, 0, &[0.001 * k as f64, (k as f64).sin()])
            .unwrap();
        let cmd = if k == 5 { f64::NAN } else { -0.5 * k as f64 };
        log.write(t, 1, &[cmd]).unwrap();
    }
    log.finish().unwrap();
}

#[test]
fn mcap_round_trip() {
    let path = dir().join("run.mcap");
    write_run(&path, 1000);
    let bytes = std::fs::read(&path).unwrap();
    let mut counts = [0usize; 2];
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        let k = (msg.log_time as f64 / 1e6).round() as usize;
        assert_eq!(msg.log_time, (k as f64 * 1e-3 * 1e9).round() as u64);
        match msg.channel.topic.as_str() {
            "/measurement" => {
                counts[0] += 1;
                assert_eq!(v["theta_mot"].as_f64().unwrap(), 0.001 * k as f64);
                assert_eq!(v["m_tb"].as_f64().unwrap(), (k as f64).sin());
                assert_eq!(msg.channel.message_encoding, "json");
                assert_eq!(msg.channel.schema.as_ref().unwrap().encoding, "jsonschema");
            }
            "/command" => {
                counts[1] += 1;
                if k == 5 {
                    assert!(v["m_mot"].is_null());
                } else {
                    assert_eq!(v["m_mot"].as_f64().unwrap(), -0.5 * k as f64);
                }
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(counts, [1000, 1000]);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.stats.unwrap().message_count, 2000);
}

#[test]
fn csv_has_one_row_per_time() {
    let path = dir().join("run.csv");
    write_run(&path, 10);
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        lines[0],
        "t,measurement.theta_mot,measurement.m_tb,command.m_mot"
    );
    assert_eq!(lines.len(), 11);
    assert!(text.starts_with("# controller: torque\n"));
    let row3: Vec<f64> = lines[4].split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(row3, vec![0.003, 0.003, 3f64.sin(), -1.5]);
}

#[test]
fn bad_writes_are_errors() {
    let path = dir().join("bad.mcap");
    let mut log = Log::create(&path, &CHANNELS, &[]).unwrap();
    assert!(matches!(
        log.write(0.0, 2, &[1.0]),
        Err(LogError::UnknownChannel(2))
    ));
    assert!(matches!(
        log.write(0.0, 1, &[1.0, 2.0]),
        Err(LogError::FieldCount {
            expected: 1,
            got: 2,
            ..
        })
    ));
    log.write(1.0, 1, &[1.0]).unwrap();
    assert!(matches!(
        log.write(0.5, 1, &[1.0]),
        Err(LogError::BadTime(_))
    ));
    assert!(matches!(
        log.write(f64::NAN, 1, &[1.0]),
        Err(LogError::BadTime(_))
    ));
    log.finish().unwrap();
    assert!(matches!(
        Log::create(dir().join("x.txt"), &CHANNELS, &[]),
        Err(LogError::UnknownFormat(_))
    ));
    let e = Log::create("/nonexistent/dir/x.mcap", &CHANNELS, &[])
        .err()
        .unwrap();
    assert!(e.to_string().contains("/nonexistent/dir/x.mcap"), "{e}");
}
