//! The robot in Foxglove's well-known schemas, JSON-encoded: what the logs (and the live
//! view) carry besides the loop's own messages, so that Foxglove's 3-D panel shows the
//! robot moving.
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | the measured tree: `world` → base link (the measured base pose, when the frame has one) → every link through its joint (the measured joint angles, our forward kinematics) → `left_sole`, `right_sole` |
//! | `/tf/plan` | `foxglove.FrameTransforms` | the planned posture, the same tree with frames prefixed `plan/`: the commanded joint angles at the measured base pose |
//! | `/scene/robot` | `foxglove.SceneUpdate` | each link's URDF geometry (boxes, cylinders, spheres, capsules as cylinders, meshes by URL) in its frame, the soles as thin boxes; the planned posture's the same, translucent |
//! | `/scene/markers` | `foxglove.SceneUpdate` | in `world`: planned and measured CoM and ZMP as spheres, each foot's ground force as an arrow at its centre of pressure (1 m per kN), the phase as text |
//!
//! Frames are the URDF's link names. Times are the loop's clock (ns), as the log's.

use crate::geometry::Shape;
use crate::kinematics::{KinematicsData, com, forward};
use crate::msg::{JointCommand, PlanTelemetry, SensorFrame};
use crate::robot::RobotModel;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde_json::{Value, json};

/// The topics and schema names: [`Frames::tick`]'s three messages are `/tf`, `/tf/plan` and
/// `/scene/markers`, in that order; [`Frames::robot_scene`]'s is `/scene/robot`.
pub const TOPICS: [(&str, &str); 4] = [
    ("/tf", "foxglove.FrameTransforms"),
    ("/tf/plan", "foxglove.FrameTransforms"),
    ("/scene/robot", "foxglove.SceneUpdate"),
    ("/scene/markers", "foxglove.SceneUpdate"),
];

/// The sole frames' names `[left, right]`.
pub const SOLE_FRAMES: [&str; 2] = ["left_sole", "right_sole"];

/// Prefix of the planned posture's frames.
pub const PLAN_PREFIX: &str = "plan/";

/// Ground force arrows' length per newton, m/N.
pub const FORCE_SCALE: f64 = 1e-3;

/// The writer's workspace: the model and two kinematics buffers.
pub struct Frames {
    model: RobotModel,
    measured: KinematicsData,
    planned: KinematicsData,
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn vec3(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn quat(q: &UnitQuaternion<f64>) -> Value {
    json!({"x": q.i, "y": q.j, "z": q.k, "w": q.w})
}

fn pose(p: &Isometry3<f64>) -> Value {
    json!({"position": vec3(&p.translation.vector), "orientation": quat(&p.rotation)})
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn transform(ns: u64, parent: &str, child: &str, t: &Isometry3<f64>) -> Value {
    json!({
        "timestamp": stamp(ns), "parent_frame_id": parent, "child_frame_id": child,
        "translation": vec3(&t.translation.vector), "rotation": quat(&t.rotation),
    })
}

/// An empty scene entity: `id` in frame `frame`, kept until replaced.
fn entity(ns: u64, frame: &str, id: &str) -> serde_json::Map<String, Value> {
    let mut e = serde_json::Map::new();
    e.insert("timestamp".into(), stamp(ns));
    e.insert("frame_id".into(), frame.into());
    e.insert("id".into(), id.into());
    e.insert("lifetime".into(), json!({"sec": 0, "nsec": 0}));
    e.insert("frame_locked".into(), true.into());
    e.insert("metadata".into(), json!([]));
    for k in [
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ] {
        e.insert(k.into(), json!([]));
    }
    e
}

fn push(e: &mut serde_json::Map<String, Value>, key: &str, v: Value) {
    if let Some(Value::Array(a)) = e.get_mut(key) {
        a.push(v);
    }
}

impl Frames {
    /// A workspace for `model`.
    pub fn new(model: RobotModel) -> Self {
        let measured = KinematicsData::new(&model);
        let planned = KinematicsData::new(&model);
        Frames {
            model,
            measured,
            planned,
        }
    }

    /// The base pose a frame gives (`None` when it has none).
    fn base(frame: &SensorFrame) -> Option<Isometry3<f64>> {
        if frame.base_valid == 0 {
            return None;
        }
        let p = frame.base_position;
        Some(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            frame.orientation()?,
        ))
    }

    /// The tree of `data` (link frames named with `prefix`), rooted at `world` when
    /// `rooted`.
    fn tree(&self, ns: u64, data: &KinematicsData, prefix: &str, rooted: bool) -> Value {
        let m = &self.model;
        let name = |i: usize| format!("{prefix}{}", m.links[i].name);
        let mut out = Vec::with_capacity(m.joints.len() + 3);
        if rooted {
            out.push(transform(ns, "world", &name(0), &data.link_poses[0]));
        }
        for j in &m.joints {
            let rel = data.link_poses[j.parent].inverse() * data.link_poses[j.child];
            out.push(transform(ns, &name(j.parent), &name(j.child), &rel));
        }
        for (leg, sole) in m.legs.iter().zip(SOLE_FRAMES) {
            out.push(transform(
                ns,
                &name(leg.foot_link),
                &format!("{prefix}{sole}"),
                &leg.sole_in_foot(),
            ));
        }
        json!({"transforms": out})
    }

    /// The robot's geometry (see the module documentation), both postures, at time `ns`.
    pub fn robot_scene(&self, ns: u64) -> Value {
        let m = &self.model;
        let mut entities = Vec::new();
        for (prefix, alpha) in [("", 1.0), (PLAN_PREFIX, 0.3)] {
            let c = if prefix.is_empty() {
                color(0.6, 0.65, 0.75, alpha)
            } else {
                color(0.2, 0.8, 0.3, alpha)
            };
            for (i, (link, vis)) in m.links.iter().zip(&m.visuals).enumerate() {
                let frame = format!("{prefix}{}", link.name);
                let mut e = entity(ns, &frame, &format!("{prefix}link/{i}"));
                for v in vis {
                    let p = pose(&v.origin);
                    match &v.shape {
                        Shape::Box { size } => push(
                            &mut e,
                            "cubes",
                            json!({
                            "pose": p, "size": {"x": size[0], "y": size[1], "z": size[2]}, "color": c}),
                        ),
                        Shape::Cylinder { radius, length } => push(
                            &mut e,
                            "cylinders",
                            json!({
                            "pose": p, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": length},
                            "bottom_scale": 1.0, "top_scale": 1.0, "color": c}),
                        ),
                        Shape::Capsule { radius, length } => push(
                            &mut e,
                            "cylinders",
                            json!({
                            "pose": p, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": length + 2.0 * radius},
                            "bottom_scale": 1.0, "top_scale": 1.0, "color": c}),
                        ),
                        Shape::Sphere { radius } => push(
                            &mut e,
                            "spheres",
                            json!({
                            "pose": p, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": 2.0 * radius}, "color": c}),
                        ),
                        Shape::Mesh { url, scale } => push(
                            &mut e,
                            "models",
                            json!({
                            "pose": p, "scale": {"x": scale[0], "y": scale[1], "z": scale[2]}, "color": c,
                            "override_color": false, "url": url, "media_type": "", "data": ""}),
                        ),
                    }
                }
                entities.push(Value::Object(e));
            }
            for (leg, sole) in m.legs.iter().zip(SOLE_FRAMES) {
                let frame = format!("{prefix}{sole}");
                let mut e = entity(ns, &frame, &format!("{prefix}{sole}"));
                let centre = Isometry3::translation(0.0, 0.0, 0.001);
                push(
                    &mut e,
                    "cubes",
                    json!({
                    "pose": pose(&centre),
                    "size": {"x": leg.sole_size[0], "y": leg.sole_size[1], "z": 0.002},
                    "color": color(0.9, 0.6, 0.1, alpha)}),
                );
                entities.push(Value::Object(e));
            }
        }
        json!({"deletions": [], "entities": entities})
    }

    /// [`Frames::tick`] of a log entry, at its status's time.
    pub fn tick_entry(&mut self, e: &crate::runlog::LogEntry) -> [Value; 3] {
        let truth = e.truth.map(|t| (t.com, t.zmp));
        self.tick(e.status.stamp_ns, &e.frame, &e.command, &e.plan, truth)
    }

    /// The measured and planned trees and the markers of one tick (`truth`: the measured
    /// CoM and ZMP from outside the robot, where known; else the CoM from the encoders and
    /// the ZMP from the foot wrenches): `[/tf, /tf/plan, /scene/markers]`.
    pub fn tick(
        &mut self,
        ns: u64,
        frame: &SensorFrame,
        command: &JointCommand,
        plan: &PlanTelemetry,
        truth: Option<([f64; 3], Option<[f64; 2]>)>,
    ) -> [Value; 3] {
        let m = &self.model;
        let n = m.nq;
        let base = Self::base(frame);
        let pose0 = base.unwrap_or_else(Isometry3::identity);
        forward(
            m,
            &mut self.measured,
            &pose0,
            &frame.q[..n.min(frame.q.len())],
        );
        forward(
            m,
            &mut self.planned,
            &pose0,
            &command.q_ref[..n.min(command.q_ref.len())],
        );
        let tf = self.tree(ns, &self.measured, "", base.is_some());
        let tf_plan = self.tree(ns, &self.planned, PLAN_PREFIX, base.is_some());
        let mut e = entity(ns, "world", "markers");
        let sphere = |p: &Vector3<f64>, d: f64, c: Value| json!({"pose": pose(&Isometry3::translation(p.x, p.y, p.z)), "size": {"x": d, "y": d, "z": d}, "color": c});
        let (com_m, zmp_m) = match truth {
            Some((c, z)) => (Vector3::new(c[0], c[1], c[2]), z),
            None => (com(m, &self.measured), None),
        };
        push(
            &mut e,
            "spheres",
            sphere(
                &Vector3::from(plan.com_ref),
                0.04,
                color(0.1, 0.8, 0.2, 0.8),
            ),
        );
        if base.is_some() {
            push(
                &mut e,
                "spheres",
                sphere(&com_m, 0.04, color(0.9, 0.2, 0.2, 0.8)),
            );
        }
        if plan.zmp_valid != 0 {
            // The planned ZMP is world already, on the stance sole's ground.
            let s = plan.stance_sole;
            let z = Vector3::new(plan.zmp_ref[0], plan.zmp_ref[1], s[2]);
            push(
                &mut e,
                "spheres",
                sphere(&z, 0.025, color(0.1, 0.8, 0.2, 0.9)),
            );
        }
        let mut cops = Vec::new();
        for (leg, w) in m.legs.iter().zip(&frame.foot_wrench) {
            if !(w[2] > 1.0) || base.is_none() {
                continue;
            }
            let sole = self.measured.link_poses[leg.foot_link] * leg.sole_in_foot();
            let cop = sole * Point3::new(-w[4] / w[2], w[3] / w[2], 0.0);
            let f = sole.rotation * Vector3::new(w[0], w[1], w[2]);
            cops.push((cop.coords, w[2]));
            let dir = UnitQuaternion::rotation_between(&Vector3::x(), &f).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2)
            });
            let len = f.norm() * FORCE_SCALE;
            push(
                &mut e,
                "arrows",
                json!({
                "pose": pose(&Isometry3::from_parts(Translation3::from(cop.coords), dir)),
                "shaft_length": (len - 0.04).max(0.0), "shaft_diameter": 0.01,
                "head_length": 0.04_f64.min(len), "head_diameter": 0.03, "color": color(0.9, 0.5, 0.1, 0.9)}),
            );
        }
        let zmp_m = zmp_m.map(|z| Vector3::new(z[0], z[1], 0.0)).or_else(|| {
            let total: f64 = cops.iter().map(|c| c.1).sum();
            (total > 0.0).then(|| cops.iter().map(|c| c.0 * c.1).sum::<Vector3<f64>>() / total)
        });
        if let Some(z) = zmp_m {
            push(
                &mut e,
                "spheres",
                sphere(&z, 0.025, color(0.9, 0.2, 0.2, 0.9)),
            );
        }
        let phase = match (plan.phase, plan.support_foot) {
            (1, 0) => "support (left)",
            (1, 1) => "support (right)",
            (2, _) => "flight",
            (3, _) => "stand",
            _ => "",
        };
        let above = Isometry3::translation(com_m.x, com_m.y, com_m.z + 0.6);
        push(
            &mut e,
            "texts",
            json!({
            "pose": pose(&above), "billboard": true, "font_size": 14.0, "scale_invariant": true,
            "color": color(1.0, 1.0, 1.0, 1.0), "text": format!("t = {:.3} s  {phase}", plan.t)}),
        );
        let markers = json!({"deletions": [], "entities": [Value::Object(e)]});
        [tf, tf_plan, markers]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: the planned ZMP marker was drawn at the stance sole plus the (already
    /// world) planned ZMP, twice the foothold away from where the plan put it.
    #[test]
    fn the_planned_zmp_marker_is_where_the_plan_puts_it() {
        let mut frames = Frames::new(RobotModel::default_robot().unwrap());
        let plan = PlanTelemetry {
            zmp_valid: 1,
            stance_sole: [1.0, -0.09, 0.0],
            zmp_ref: [1.01, -0.08],
            ..PlanTelemetry::default()
        };
        let [_, _, markers] = frames.tick(
            0,
            &SensorFrame::default(),
            &JointCommand::default(),
            &plan,
            None,
        );
        let spheres = markers["entities"][0]["spheres"].as_array().unwrap();
        let at = |s: &Value| {
            let p = &s["pose"]["position"];
            [
                p["x"].as_f64().unwrap(),
                p["y"].as_f64().unwrap(),
                p["z"].as_f64().unwrap(),
            ]
        };
        assert!(
            spheres.iter().any(|s| at(s) == [1.01, -0.08, 0.0]),
            "{spheres:?}"
        );
    }
}
