//! The simulation's MCAP log is the real-time loop's log plus the truth: one message per
//! tick on each of the loop's four topics and on `/ezr/truth`, with the documented fields,
//! matching the records the metrics were computed from.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, RunOptions, Scenario, simulate_with};
use std::collections::BTreeMap;

fn close(a: &serde_json::Value, b: &[f64]) -> bool {
    let a = a.as_array().unwrap();
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x.as_f64().unwrap() - y).abs() <= 1e-12 * y.abs().max(1.0))
}

#[test]
fn the_simulation_log_holds_every_tick_on_the_loop_topics_and_the_truth() {
    let model = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Hop, &model).unwrap();
    let path = std::env::temp_dir().join(format!("ezr-log-test-{}.mcap", std::process::id()));
    let opts = RunOptions {
        log: Some(path.clone()),
        ..RunOptions::default()
    };
    let (m, recs) = simulate_with(&model, &cfg, &opts, &mut |_| {}).unwrap();
    assert!(!m.fell, "{m:?}");
    let bytes = std::fs::read(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let mut count = BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        let topic = msg.channel.topic.clone();
        let k = *count.get(&topic).unwrap_or(&0usize);
        count.insert(topic.clone(), k + 1);
        if topic == "/ezr/metrics" {
            // One message after the last tick: the run's metrics, tracking included.
            assert_eq!(msg.channel.schema.as_ref().unwrap().name, "ezr.Metrics");
            assert_eq!(v["flights"].as_u64().unwrap() as usize, m.flights);
            let t = &m.tracking;
            assert!(
                close(
                    &serde_json::json!([v["zmp_error_rms_m"]]),
                    &[t.zmp_error_rms_m.unwrap()]
                ),
                "{v}"
            );
            assert!(
                close(
                    &serde_json::json!([v["com_error_max_m"]]),
                    &[t.com_error_max_m.unwrap()]
                ),
                "{v}"
            );
            assert_eq!(
                v["touchdowns"].as_array().unwrap().len(),
                t.touchdowns.len()
            );
            assert!(
                v["tipping_fraction"].is_number()
                    && v["touchdown_placement_error_max_m"].is_number()
            );
            continue;
        }
        let r = &recs[k];
        match topic.as_str() {
            "/ezr/rt/plan" => {
                assert!(close(&serde_json::json!([v["t"]]), &[r.t]), "{v}");
                assert!(close(&v["com_ref"], &r.com_ref), "{v}");
                assert!(close(&v["com_cmd"], &r.com_cmd), "{v}");
                match (r.zmp_ref, r.zmp_cmd) {
                    (Some(zr), Some(zc)) => {
                        assert!(
                            close(&v["zmp_ref"], &zr) && close(&v["zmp_cmd"], &zc),
                            "{v}"
                        );
                        // Regression: the world ZMP key added the stance sole to the
                        // (already world) reference a second time.
                        assert!(close(&v["zmp_ref_world"], &zr), "{v}");
                        let sole = r.stance_sole.unwrap();
                        assert!((zr[0] - sole[0]).hypot(zr[1] - sole[1]) < 0.2, "{v}");
                    }
                    _ => assert!(v["zmp_ref"].is_null() && v["zmp_cmd"].is_null(), "{v}"),
                }
                assert_eq!(
                    msg.channel.schema.as_ref().unwrap().name,
                    "ezr.PlanTelemetry"
                );
            }
            "/ezr/rt/command" => assert!(close(&v["q_ref"], &r.q_ref), "{v}"),
            "/ezr/rt/sensors" => {
                assert_eq!(v["q"].as_array().unwrap().len(), model.nq);
                assert_eq!(v["names"].as_array().unwrap().len(), model.nq);
            }
            "/ezr/rt/status" => assert_eq!(v["tick"].as_u64().unwrap(), k as u64 + 1),
            "/ezr/truth" => {
                assert!(close(&v["com"], &r.measured.com), "{v}");
                let f = &r.measured.feet;
                assert!(close(&v["grf_z"], &[f[0].force_z, f[1].force_z]), "{v}");
                // The log's time is the simulated time of the tick's frame, ns.
                // (the frame before the step: one 1 ms period earlier).
                let want = ((r.measured.t - cfg.dt) * 1e9).round() as i64;
                assert!(
                    (msg.log_time as i64 - want).abs() <= 1,
                    "{} {want}",
                    msg.log_time
                );
            }
            // The 3-D channels (`python/tests/test_log3d.py` checks their content).
            "/tf" | "/tf/plan" => {
                assert_eq!(
                    msg.channel.schema.as_ref().unwrap().name,
                    "foxglove.FrameTransforms"
                );
                assert!(v["transforms"].as_array().unwrap().len() > model.joints.len());
            }
            "/scene/robot" | "/scene/markers" => {
                assert_eq!(
                    msg.channel.schema.as_ref().unwrap().name,
                    "foxglove.SceneUpdate"
                );
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    let n = recs.len();
    assert!(n > 1000);
    let want: BTreeMap<String, usize> = [
        "/ezr/rt/command",
        "/ezr/rt/plan",
        "/ezr/rt/sensors",
        "/ezr/rt/status",
        "/ezr/truth",
        "/tf",
        "/tf/plan",
        "/scene/markers",
    ]
    .into_iter()
    .map(|t| (t.to_string(), n))
    .chain([("/ezr/metrics".to_string(), 1)])
    // The robot's geometry once a second, from the first tick.
    .chain([("/scene/robot".to_string(), n.div_ceil(1000))])
    .collect();
    assert_eq!(count, want);
}

#[test]
fn a_log_path_that_cannot_be_created_fails_before_the_run_and_names_the_path() {
    let model = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Run, &model).unwrap();
    let path = std::env::temp_dir().join("ezr-no-such-dir").join("x.mcap");
    let opts = RunOptions {
        log: Some(path.clone()),
        ..RunOptions::default()
    };
    let mut ticks = 0;
    let e = simulate_with(&model, &cfg, &opts, &mut |_| ticks += 1).unwrap_err();
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    assert_eq!(ticks, 0, "the run started before the log failed");
}
