//! The MCAP log reads back: three channels, one message each per record, the documented
//! fields.
use ezr_core::plan::{Foot, PhaseLabel};
use ezr_sim::log::write_mcap;
use ezr_sim::scenario::Record;

#[test]
fn mcap_log_round_trips() {
    let mut recs = vec![];
    for k in 0..50 {
        let mut r = Record {
            t: k as f64 * 0.001,
            phase: Some(if k < 25 {
                PhaseLabel::Support
            } else {
                PhaseLabel::Flight
            }),
            ..Record::default()
        };
        r.support_foot = (k < 25).then_some(Foot::Right);
        r.com_ref = [0.0, -0.09, 0.8 + k as f64 * 1e-3];
        r.q_ref = vec![0.1; 12];
        r.measured.q = vec![0.2; 12];
        r.measured.feet[1].force_z = if k < 25 { 545.0 } else { 0.0 };
        recs.push(r);
    }
    let path = std::env::temp_dir().join(format!("ezr-log-test-{}.mcap", std::process::id()));
    let names: Vec<String> = (0..12).map(|i| format!("j{i}")).collect();
    write_mcap(&path, &recs, &names).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let mut count = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let topic = m.channel.topic.clone();
        *count.entry(topic.clone()).or_insert(0) += 1;
        let t = v["t"].as_f64().unwrap();
        assert_eq!(m.log_time, (t * 1e9).round() as u64);
        match topic.as_str() {
            "/ezr/plan" => {
                let k = (t * 1000.0).round() as usize;
                assert_eq!(v["phase"], if k < 25 { "support" } else { "flight" });
                assert!((v["com"][2].as_f64().unwrap() - (0.8 + k as f64 * 1e-3)).abs() < 1e-12);
                assert_eq!(m.channel.schema.as_ref().unwrap().name, "ezr.Plan");
            }
            "/ezr/measured" => assert!(v["grf_z"][1].as_f64().unwrap() >= 0.0),
            "/ezr/joints" => assert_eq!(v["names"].as_array().unwrap().len(), 12),
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(
        count.values().copied().collect::<Vec<_>>(),
        vec![50, 50, 50]
    );
}
