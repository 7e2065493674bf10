//! `landing-sim SCENARIO --mcap FILE`: the MCAP file read back as Foxglove reads it — the
//! channels with their Foxglove schemas, one message per log row (per solve on `/solver`),
//! JSON that parses and holds the logged values — and a file it did not write left alone.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;

use landing_sim::mcap_log::TOPICS;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("landing-sim-mcap-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A short landing: the drone behind the moving boat.
const SCENARIO: &str = "name: t\nseed: 1\nduration_s: 20\nboat:\n  speed: 3.0\ndrone:\n  x: -10\n  y: 2\n  z: 7\n  vx: 3.0\n";

/// Equal up to the last bits (serde_json's default float parser may round by an ulp).
fn close(a: &serde_json::Value, b: f64) -> bool {
    a.as_f64()
        .is_some_and(|a| (a - b).abs() <= 1e-12 * (1.0 + b.abs()))
}

/// The messages of an MCAP file by topic: (log time in ns, JSON).
fn read_back(bytes: &[u8]) -> BTreeMap<String, Vec<(u64, serde_json::Value)>> {
    let mut by_topic: BTreeMap<String, Vec<(u64, serde_json::Value)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).expect("an MCAP file") {
        let m = m.expect("a readable message");
        assert_eq!(m.channel.message_encoding, "json");
        let v = serde_json::from_slice(&m.data).expect("the message is JSON");
        by_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
    }
    by_topic
}

#[test]
fn the_mcap_file_holds_every_channel_with_foxglove_schemas_and_one_message_per_row() {
    let d = temp("run");
    let spec = d.join("s.yaml");
    std::fs::write(&spec, SCENARIO).unwrap();
    let file = d.join("run.mcap");
    let o = Command::new(env!("CARGO_BIN_EXE_landing-sim"))
        .arg(&spec)
        .args(["--no-plots", "--out-dir"])
        .arg(d.join("out"))
        .arg("--mcap")
        .arg(&file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&file).unwrap();

    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let mut schemas: Vec<(String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (c.topic.clone(), s.name.clone(), s.encoding.clone())
        })
        .collect();
    schemas.sort();
    let want = [
        ("/boat/pose", "foxglove.PoseInFrame"),
        ("/drone/pose", "foxglove.PoseInFrame"),
        ("/margins", "landing_sim.Margins"),
        ("/plan", "foxglove.SceneUpdate"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/solver", "landing_sim.Solver"),
        ("/tf", "foxglove.FrameTransforms"),
    ];
    let got: Vec<(&str, &str)> = schemas
        .iter()
        .map(|(t, n, _)| (t.as_str(), n.as_str()))
        .collect();
    assert_eq!(got, want);
    assert!(schemas.iter().all(|(_, _, e)| e == "jsonschema"));

    // The log the same run wrote as CSV: one row per controller step.
    let csv = std::fs::read_to_string(d.join("out/log.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let solves = rows
        .iter()
        .filter(|r| r[col("h_status")] != 0.0 || r[col("v_status")] != 0.0)
        .count();
    let first_plan = rows
        .iter()
        .position(|r| r[col("h_status")] == 1.0 || r[col("h_status")] == 2.0)
        .expect("a horizontal plan");
    let plans = rows.len() - first_plan;
    assert!(rows.len() > 10 && solves > 0);

    let msgs = read_back(&bytes);
    assert_eq!(msgs.len(), TOPICS.len(), "every topic has messages");
    for topic in TOPICS {
        let want = match topic {
            "/solver" => solves,
            "/plan" => plans,
            _ => rows.len(),
        };
        assert_eq!(msgs[topic].len(), want, "messages on {topic}");
        assert!(
            msgs[topic].windows(2).all(|w| w[0].0 <= w[1].0),
            "{topic} in time order"
        );
    }
    let stats = summary.stats.expect("statistics");
    assert_eq!(
        stats.message_count as usize,
        5 * rows.len() + solves + plans
    );

    // The values are the logged ones.
    for (i, (ns, pose)) in msgs["/drone/pose"].iter().enumerate() {
        let r = &rows[i];
        assert_eq!(*ns, (r[col("t")] * 1e9).round() as u64);
        let p = &pose["pose"]["position"];
        assert!(close(&p["x"], r[col("x")]), "{p} against row {i}");
        assert!(close(&p["z"], r[col("z")]), "{p} against row {i}");
        let q = &pose["pose"]["orientation"];
        let norm: f64 = ["x", "y", "z", "w"]
            .iter()
            .map(|k| q[k].as_f64().unwrap().powi(2))
            .sum();
        assert!((norm - 1.0).abs() < 1e-12);
    }
    let boat = &msgs["/boat/pose"][0].1["pose"]["position"];
    assert!(close(&boat["x"], rows[0][col("x_b")]));
    let scene = &msgs["/scene"][0].1["entities"];
    let ids: Vec<&str> = scene
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["deck", "platform", "drone"]);
    let m = &msgs["/margins"][0].1;
    let margin = rows[0][col("dh")] - rows[0][col("safety_min_dh")];
    assert!(close(&m["safety_margin_m"], margin));
    let (ns, plan) = &msgs["/plan"][0];
    assert_eq!(*ns, (rows[first_plan][col("t")] * 1e9).round() as u64);
    let points = plan["entities"][0]["lines"][0]["points"]
        .as_array()
        .unwrap();
    assert_eq!(points.len(), ship_landing::horizontal::N + 1);
    let tf = &msgs["/tf"][0].1["transforms"];
    assert_eq!(tf[1]["child_frame_id"], "boat");

    // Run again over its own file: replaced.
    let again = Command::new(env!("CARGO_BIN_EXE_landing-sim"))
        .arg(&spec)
        .args(["--no-plots", "--out-dir"])
        .arg(d.join("out"))
        .arg("--mcap")
        .arg(&file)
        .output()
        .unwrap();
    assert!(again.status.success());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_file_it_did_not_write_is_not_overwritten() {
    let d = temp("foreign");
    let spec = d.join("s.yaml");
    std::fs::write(&spec, SCENARIO).unwrap();
    let file = d.join("notes.mcap");
    std::fs::write(&file, "my notes\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_landing-sim"))
        .arg(&spec)
        .args(["--no-plots", "--out-dir"])
        .arg(d.join("out"))
        .arg("--mcap")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite"));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "my notes\n");
    let _ = std::fs::remove_dir_all(&d);
}
