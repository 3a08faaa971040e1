//! Plans the paper's one-legged vertical jump (T_f = 0.12 s, T_s = 0.75 s, 5 jumps) for a
//! human-scale robot with an unsymmetric inertia tensor and prints a phase table.
//!
//! Run: `cargo run --release --example paper_jump`
use ezr::core::gait::{VerticalJumpParams, vertical_jumps};
use ezr::core::plan::PhaseLabel;
use ezr::core::{Inertia, Planner, RigidBody, Sample};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 60 kg, inertia about the CoM in URDF convention (matrix elements), kg·m².
    let body = RigidBody::new(
        60.0,
        Inertia::from_urdf(5.2, -0.05, 0.12, 4.9, -0.03, 1.1),
        9.81,
    )?;
    let params = VerticalJumpParams::paper();
    let plan = vertical_jumps::<16>(&body, &params)?;
    let mut planner = Planner::new(body, plan)?;
    let mut samples = vec![Sample::default(); planner.sample_count()];
    let n = planner.fill(&mut samples)?;
    let samples = &samples[..n];
    println!(
        "EZR: the paper's one-legged vertical jump, {} samples at {} ms",
        n,
        params.dt * 1e3
    );
    println!(
        "{:>5} {:>8} {:>8} {:>8} {:>9} {:>9} {:>10} {:>10}",
        "phase", "kind", "start s", "dur s", "z min m", "z max m", "GRF max N", "|zmp| mm"
    );
    let mut i = 0;
    while i < samples.len() {
        let k = samples[i].phase_index;
        let j = samples[i..]
            .iter()
            .position(|s| s.phase_index != k)
            .map_or(samples.len(), |p| i + p);
        let ph = &samples[i..j.min(samples.len())];
        let (zmin, zmax) = ph
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s.com.p[2]), b.max(s.com.p[2]))
            });
        let grf = ph.iter().map(|s| s.grf_z).fold(0.0, f64::max);
        let zmp = ph
            .iter()
            .filter_map(|s| s.zmp)
            .map(|z| z[0].hypot(z[1]))
            .fold(0.0, f64::max);
        let kind = if ph[0].phase == Some(PhaseLabel::Flight) {
            "flight"
        } else {
            "support"
        };
        let end = samples.get(j).map_or(ph[ph.len() - 1].t, |s| s.t);
        println!(
            "{:>5} {:>8} {:>8.3} {:>8.3} {:>9.4} {:>9.4} {:>10.1} {:>10.3}",
            k,
            kind,
            ph[0].t,
            end - ph[0].t,
            zmin,
            zmax,
            grf,
            zmp * 1e3
        );
        i = j;
    }
    let apex = samples
        .iter()
        .map(|s| s.com.p[2])
        .fold(f64::NEG_INFINITY, f64::max);
    let drift = samples
        .iter()
        .map(|s| s.com.p[0].hypot(s.com.p[1]))
        .fold(0.0, f64::max);
    println!(
        "apex {:.4} m (lift-off at {:.3} m), largest horizontal CoM excursion {:.2e} m",
        apex, params.z_stand, drift
    );
    Ok(())
}
