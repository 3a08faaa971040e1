//! Python bindings of the EZR planner: the extension module `ezr._ezr`, re-exported by the
//! pure-Python package `ezr` (see `python/ezr`). numpy arrays in and out; planning runs
//! with the GIL released; every core error becomes `ezr.EzrError`, a `ValueError`.
#![forbid(unsafe_code)]

use ezr_core::gait::{
    self, DEFAULT_SOLE, GAIT_PHASES, MAX_CYCLES, MAX_STRIDES, RunParams, VerticalJumpParams,
};
use ezr_core::plan::{
    DT_RANGE, DURATION_RANGE, Foot, FootMotion, MAX_DT, MAX_DURATION, MAX_SAMPLES, MIN_DT, Phase,
    PhaseKind, PhaseLabel, Plan,
};
use ezr_core::planner::OrbitStats;
use ezr_core::quintic::{Boundary, Quintic};
use ezr_core::sequencer::{
    CommandTimeline, GaitCommand, Limit, MAX_COMMANDS, Sequencer, SequencerParams,
};
use ezr_core::spherical::{Angles, tilt_from_angles};
use ezr_core::support::{SupportPhase, SupportState, ZMP_KNOTS, ZSchedule, ZmpKnots};
use ezr_core::zmp_reference::SupportPolygon;
use ezr_core::{AngularVelocityModel, Inertia, Planner, RigidBody, Sample};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString};

create_exception!(
    ezr,
    EzrError,
    PyValueError,
    "A planner input or state outside its allowed range; the message names the field."
);

fn err(e: impl std::fmt::Display) -> PyErr {
    EzrError::new_err(e.to_string())
}

/// A number for a message: plain when ordinary, in exponent form when huge or tiny.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A short description of a Python value for a message (its repr, cut at 60 characters).
fn show(v: &Bound<'_, PyAny>) -> String {
    let r = v
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    if r.chars().count() > 60 {
        format!("{}...", r.chars().take(57).collect::<String>())
    } else {
        r
    }
}

/// A count (`strides`, `cycles`): an integer from 1 to `max`. Converted by hand: a
/// negative or huge int or a non-integer is an EzrError naming the parameter (pyo3's own
/// conversion to `usize` raises OverflowError or TypeError).
fn count(name: &str, v: &Bound<'_, PyAny>, max: usize) -> PyResult<usize> {
    match v.extract::<i64>() {
        Ok(n) => match usize::try_from(n) {
            Ok(k) if (1..=max).contains(&k) => Ok(k),
            _ => Err(err(format_args!("{name} = {n}: allowed 1 to {max}"))),
        },
        Err(_) => Err(err(format_args!(
            "{name} = {}: allowed an integer from 1 to {max}",
            show(v)
        ))),
    }
}

/// An optional count, `None` when not given.
fn opt_count(name: &str, v: Option<&Bound<'_, PyAny>>, max: usize) -> PyResult<Option<usize>> {
    v.filter(|v| !v.is_none())
        .map(|v| count(name, v, max))
        .transpose()
}

/// The items of a sequence (list, tuple, array; not a string), at most `max` of them
/// (`None` when there are more). `what` describes the expected value for the message.
fn items<'py>(
    name: &str,
    v: &Bound<'py, PyAny>,
    max: usize,
    what: &str,
) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
    let not_seq = || err(format_args!("{name} must be {what}, got {}", show(v)));
    if v.is_instance_of::<PyString>() || v.is_instance_of::<PyBytes>() {
        return Err(not_seq());
    }
    let mut out = Vec::new();
    for item in v.try_iter().map_err(|_| not_seq())? {
        if out.len() == max {
            return Ok(None);
        }
        // An error raised by the iterator itself (e.g. KeyboardInterrupt) is passed on.
        out.push(item?);
    }
    Ok(Some(out))
}

/// `N` numbers given as a sequence (a tuple, list or 1-D array), converted by hand so that a
/// wrong shape or type is an EzrError naming the parameter.
fn numbers<const N: usize>(name: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    let wrong = || err(format_args!("{name} must be {what}, got {}", show(v)));
    let xs = items(name, v, N, what)?.ok_or_else(wrong)?;
    if xs.len() != N {
        return Err(wrong());
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(&xs) {
        *o = x.extract::<f64>().map_err(|_| wrong())?;
    }
    Ok(out)
}

/// A 3x3 matrix given as 3 rows of 3 numbers (nested lists or tuples, a 2-D array).
fn matrix3(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[[f64; 3]; 3]> {
    let what = "a 3x3 matrix (3 rows of 3 numbers)";
    let wrong = || err(format_args!("{name} must be {what}, got {}", show(v)));
    let rows = items(name, v, 3, what)?.ok_or_else(wrong)?;
    if rows.len() != 3 {
        return Err(wrong());
    }
    let mut m = [[0.0; 3]; 3];
    for (i, (out, row)) in m.iter_mut().zip(&rows).enumerate() {
        *out = numbers::<3>(name, row, what).map_err(|_| {
            err(format_args!(
                "{name} must be {what}: row {i} is {}",
                show(row)
            ))
        })?;
    }
    Ok(m)
}

/// ZMP knots `(t, x, y)`: 1 to ZMP_KNOTS rows of 3 numbers.
fn knots(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let what = "a sequence of (t, x, y) knots";
    let Some(rows) = items(name, v, ZMP_KNOTS, what)? else {
        let n = v
            .len()
            .map_or_else(|_| format!("more than {ZMP_KNOTS}"), |n| n.to_string());
        return Err(err(format_args!(
            "{name} has {n} knots: at most {ZMP_KNOTS} allowed"
        )));
    };
    if rows.is_empty() {
        return Err(err(format_args!(
            "{name} must be {what}: got none, allowed 1 to {ZMP_KNOTS} knots"
        )));
    }
    rows.iter()
        .enumerate()
        .map(|(i, row)| {
            numbers::<3>(name, row, what).map_err(|_| {
                err(format_args!(
                    "{name} must be {what}: knot {i} is {}",
                    show(row)
                ))
            })
        })
        .collect()
}

/// The caps on `dt` (s) and on a plan of `duration` seconds ticked at it: duration in
/// (0, MAX_DURATION], dt in [MIN_DT, MAX_DT], at most MAX_SAMPLES samples. Checked before
/// anything is planned or allocated.
fn check_plan_size(duration: f64, dt: f64) -> PyResult<()> {
    if !(duration > 0.0 && duration <= MAX_DURATION) {
        return Err(err(format_args!(
            "duration = {} s: allowed {DURATION_RANGE}",
            num(duration)
        )));
    }
    if !(MIN_DT..=MAX_DT).contains(&dt) {
        return Err(err(format_args!("dt = {} s: allowed {DT_RANGE}", num(dt))));
    }
    let samples = (duration / dt).round() + 1.0;
    if samples > MAX_SAMPLES as f64 {
        return Err(err(format_args!(
            "dt = {} s: duration = {} s would take {} samples, at most {MAX_SAMPLES}; allowed dt >= {} s for this duration",
            num(dt),
            num(duration),
            num(samples),
            num(duration / (MAX_SAMPLES - 1) as f64)
        )));
    }
    Ok(())
}

fn model(name: &str) -> PyResult<AngularVelocityModel> {
    match name {
        "twist_free" => Ok(AngularVelocityModel::TwistFree),
        "paper" => Ok(AngularVelocityModel::Paper),
        other => Err(err(format_args!(
            "angular_velocity = {other:?}: allowed \"twist_free\" or \"paper\""
        ))),
    }
}

fn foot(name: &str) -> PyResult<Foot> {
    match name {
        "right" => Ok(Foot::Right),
        "left" => Ok(Foot::Left),
        other => Err(err(format_args!(
            "foot = {other:?}: allowed \"right\" or \"left\""
        ))),
    }
}

/// The robot as one rigid body: mass (kg), 3×3 inertia matrix about the CoM (kg·m²,
/// support-frame axes, off-diagonals are matrix elements as in URDF), gravity (m/s²).
/// An all-zero inertia gives a point mass.
#[pyclass(frozen, name = "RigidBody", module = "ezr")]
#[derive(Clone, Copy)]
struct PyRigidBody {
    inner: RigidBody,
}

#[pymethods]
impl PyRigidBody {
    #[new]
    #[pyo3(signature = (mass, inertia, gravity = 9.81))]
    fn new(mass: f64, inertia: &Bound<'_, PyAny>, gravity: f64) -> PyResult<Self> {
        let m = matrix3("inertia", inertia)?;
        let inner = if m.iter().flatten().all(|v| *v == 0.0) {
            RigidBody::point_mass(mass, gravity)
        } else {
            RigidBody::new(mass, Inertia::from_matrix(m), gravity)
        }
        .map_err(err)?;
        Ok(PyRigidBody { inner })
    }

    /// Mass, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass()
    }
    /// Gravity, m/s².
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }
    /// Inertia matrix about the CoM, kg·m² (a new 3×3 array).
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.inner.inertia().matrix();
        let flat: Vec<f64> = m.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([3, 3])?.into_any())
    }
    fn __repr__(&self) -> String {
        format!(
            "RigidBody(mass={}, inertia={:?}, gravity={})",
            self.inner.mass(),
            self.inner.inertia().matrix(),
            self.inner.gravity()
        )
    }
}

/// Columns gathered while ticking, handed to numpy without copying.
#[derive(Default)]
struct Columns {
    n: usize,
    f: Vec<(&'static str, usize, Vec<f64>)>,
    i8s: Vec<(&'static str, Vec<i8>)>,
}

/// Step a planner to its end and collect the named columns of every sample.
fn collect<const N: usize>(
    planner: &mut Planner<N>,
    support_only: bool,
) -> Result<Columns, ezr_core::planner::StepError> {
    // The foot that lands at the end of each flight (the next support's foot), else the
    // previous support's: the "swing foot" of flight samples.
    let plan = planner.plan();
    let support_foot_of = |i: usize| match plan.phase(i).map(|p| &p.kind) {
        Some(PhaseKind::Support { foot, .. }) => Some(*foot),
        _ => None,
    };
    let landing_foot: Vec<Foot> = (0..plan.len())
        .map(|i| {
            support_foot_of(i + 1)
                .or(i.checked_sub(1).and_then(support_foot_of))
                .unwrap_or(Foot::Right)
        })
        .collect();
    let landing = |s: &Sample| {
        landing_foot
            .get(s.phase_index)
            .copied()
            .unwrap_or(Foot::Right)
    };
    let mut c = Collector::new(planner.sample_count(), support_only);
    c.push(planner.current(), landing(planner.current()));
    while !planner.is_finished() {
        let s = planner.advance([0.0; 2])?;
        c.push(s, landing(s));
    }
    Ok(c.finish())
}

/// The named columns of samples, gathered one by one.
struct Collector {
    support_only: bool,
    t: Vec<f64>,
    phase: Vec<i8>,
    phase_index: Vec<f64>,
    support: Vec<i8>,
    ang: [Vec<f64>; 6],
    rel: [Vec<f64>; 6],
    com: Vec<f64>,
    comv: Vec<f64>,
    coma: Vec<f64>,
    feet: [Vec<f64>; 2],
    swing: Vec<f64>,
    zmp: Vec<f64>,
    zmpw: Vec<f64>,
    grf: Vec<f64>,
    heading: Vec<f64>,
    feet_yaw: Vec<f64>,
}

impl Collector {
    fn new(n: usize, support_only: bool) -> Self {
        Collector {
            support_only,
            t: Vec::with_capacity(n),
            phase: Vec::with_capacity(n),
            phase_index: Vec::with_capacity(n),
            support: Vec::with_capacity(n),
            ang: [(); 6].map(|_| Vec::with_capacity(n)),
            rel: [(); 6].map(|_| Vec::with_capacity(n)),
            com: Vec::with_capacity(3 * n),
            comv: Vec::with_capacity(3 * n),
            coma: Vec::with_capacity(3 * n),
            feet: [Vec::with_capacity(3 * n), Vec::with_capacity(3 * n)],
            swing: Vec::with_capacity(3 * n),
            zmp: Vec::with_capacity(2 * n),
            zmpw: Vec::with_capacity(2 * n),
            grf: Vec::with_capacity(n),
            heading: Vec::with_capacity(n),
            feet_yaw: Vec::with_capacity(2 * n),
        }
    }

    /// Add sample `s`; `landing` is the foot that lands at the end of its flight (the
    /// swing foot of a flight sample).
    fn push(&mut self, s: &Sample, landing: Foot) {
        self.t.push(s.t);
        let a = s.angles.unwrap_or_default();
        for (c, v) in self.ang.iter_mut().zip([
            a.theta,
            a.phi,
            a.theta_dot,
            a.phi_dot,
            a.theta_ddot,
            a.phi_ddot,
        ]) {
            c.push(v);
        }
        let r = s.com_support.unwrap_or_default();
        for (c, v) in self
            .rel
            .iter_mut()
            .zip([r.p[0], r.p[1], r.p[2], r.v[0], r.v[1], r.v[2]])
        {
            c.push(v);
        }
        let z = s.zmp.unwrap_or_default();
        self.grf.push(s.grf_z);
        if self.support_only {
            self.zmp.extend_from_slice(&z);
            return;
        }
        self.phase.push(match s.phase {
            Some(PhaseLabel::Flight) => 1i8,
            Some(PhaseLabel::Stand) => 2,
            Some(PhaseLabel::Support) | None => 0,
        });
        self.phase_index.push(s.phase_index as f64);
        self.support.push(match s.support_foot {
            None => -1i8,
            Some(f) => f.index() as i8,
        });
        self.heading.push(s.heading);
        self.feet_yaw.extend_from_slice(&s.feet_yaw);
        self.com.extend_from_slice(&s.com.p);
        self.comv.extend_from_slice(&s.com.v);
        self.coma.extend_from_slice(&s.com.a);
        for (col, p) in self.feet.iter_mut().zip(&s.feet) {
            col.extend_from_slice(p);
        }
        // Swing foot: the non-stance foot in support; in flight the foot that lands next.
        let sw = match s.support_foot {
            Some(f) => f.other(),
            None => landing,
        };
        self.swing.extend_from_slice(&s.feet[sw.index()]);
        self.zmp.extend_from_slice(&z);
        // The ZMP's frame origin (a support's foothold, a stand's point between the feet):
        // where the CoM is less its position in that frame.
        match (s.zmp, s.com_support) {
            (Some(_), Some(rel)) => self
                .zmpw
                .extend_from_slice(&[s.com.p[0] - rel.p[0] + z[0], s.com.p[1] - rel.p[1] + z[1]]),
            _ => self.zmpw.extend_from_slice(&[0.0, 0.0]),
        }
    }

    fn finish(self) -> Columns {
        let [theta, phi, theta_dot, phi_dot, theta_ddot, phi_ddot] = self.ang;
        let [x, y, z, x_dot, y_dot, z_dot] = self.rel;
        let mut c = Columns {
            n: self.t.len(),
            ..Columns::default()
        };
        c.f.push(("t", 1, self.t));
        for (name, v) in [
            ("theta", theta),
            ("phi", phi),
            ("theta_dot", theta_dot),
            ("phi_dot", phi_dot),
            ("theta_ddot", theta_ddot),
            ("phi_ddot", phi_ddot),
            ("grf_z", self.grf),
        ] {
            c.f.push((name, 1, v));
        }
        if self.support_only {
            for (name, v) in [
                ("x", x),
                ("y", y),
                ("z", z),
                ("x_dot", x_dot),
                ("y_dot", y_dot),
                ("z_dot", z_dot),
            ] {
                c.f.push((name, 1, v));
            }
            let (zx, zy): (Vec<f64>, Vec<f64>) = self.zmp.chunks(2).map(|p| (p[0], p[1])).unzip();
            c.f.push(("zmp_x", 1, zx));
            c.f.push(("zmp_y", 1, zy));
        } else {
            let [fl, fr] = self.feet;
            for (name, w, v) in [
                ("phase_index", 1, self.phase_index),
                ("com", 3, self.com),
                ("com_velocity", 3, self.comv),
                ("com_acceleration", 3, self.coma),
                ("foot_left", 3, fl),
                ("foot_right", 3, fr),
                ("swing_foot", 3, self.swing),
                ("zmp", 2, self.zmp),
                ("zmp_world", 2, self.zmpw),
                ("heading", 1, self.heading),
                ("feet_yaw", 2, self.feet_yaw),
            ] {
                c.f.push((name, w, v));
            }
            c.i8s.push(("phase", self.phase));
            c.i8s.push(("support_foot", self.support));
        }
        c
    }
}

/// Arrays of a planned phase or gait, as attributes (numpy float64 / int8 arrays, one row
/// per control tick, t = 0 included).
#[pyclass(name = "Trajectory", module = "ezr")]
struct Trajectory {
    arrays: Py<PyDict>,
    /// A named dict of scalar results (`report` of plans, `metrics` of simulations).
    report: Option<(&'static str, Py<PyDict>)>,
}

#[pymethods]
impl Trajectory {
    fn __getattr__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        if let Some((key, r)) = &self.report {
            if name == *key {
                return Ok(r.clone_ref(py).into_any());
            }
        }
        match self.arrays.bind(py).get_item(name)? {
            Some(v) => Ok(v.unbind()),
            None => Err(pyo3::exceptions::PyAttributeError::new_err(
                name.to_string(),
            )),
        }
    }
    /// Names of the arrays.
    fn keys(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        self.arrays.bind(py).keys().extract()
    }
    /// The arrays as a dict.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        Ok(self.arrays.bind(py).copy()?.unbind())
    }
    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        match self.arrays.bind(py).get_item("t")? {
            Some(t) => t.len(),
            None => Ok(0),
        }
    }
    fn __dir__(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        let mut k = self.keys(py)?;
        if let Some((key, _)) = &self.report {
            k.push((*key).into());
        }
        Ok(k)
    }
}

fn to_py(
    py: Python<'_>,
    c: Columns,
    report: Option<(&'static str, Py<PyDict>)>,
) -> PyResult<Trajectory> {
    let d = PyDict::new(py);
    for (name, w, v) in c.f {
        let a = PyArray1::from_vec(py, v);
        if w == 1 {
            d.set_item(name, a)?;
        } else {
            d.set_item(name, a.reshape([c.n, w])?)?;
        }
    }
    for (name, v) in c.i8s {
        d.set_item(name, PyArray1::from_vec(py, v))?;
    }
    Ok(Trajectory {
        arrays: d.unbind(),
        report,
    })
}

fn boundary(name: &'static str, v: [f64; 3]) -> PyResult<Boundary> {
    for (x, part) in v.iter().zip(["position", "velocity", "acceleration"]) {
        if !x.is_finite() {
            return Err(err(format_args!("{name} {part} must be finite")));
        }
    }
    Ok(Boundary::new(v[0], v[1], v[2]))
}

/// Resolve one support phase.
///
/// duration, dt: s (duration a whole number of ticks). z_start, z_end: (position m,
/// velocity m/s, acceleration m/s²) of the quintic CoM height above the sole. zmp: up to 8
/// knots (t s, x m, y m) in the support frame, t from 0 strictly increasing, interpolated
/// linearly and held after the last; each inside ``polygon`` (x_min, x_max, y_min, y_max),
/// m, default ``default_sole()``. theta0 (rad, 0 to MAX_ZENITH), phi0 (rad), rates rad/s.
/// angular_velocity: "twist_free" (default, bounded at the vertical) or "paper" (eq. 7).
/// Caps: duration at most 600 s (MAX_DURATION), dt from 1e-5 to 0.1 s (MIN_DT, MAX_DT), at
/// most 1e7 samples (MAX_SAMPLES), checked before anything is allocated. Raises EzrError.
/// Releases the GIL while planning.
///
#[pyfunction]
#[pyo3(signature = (body, *, duration, dt, z_start, z_end, zmp, theta0, phi0, theta_dot0 = 0.0, phi_dot0 = 0.0, angular_velocity = "twist_free", polygon = None))]
#[allow(clippy::too_many_arguments)]
fn support_phase(
    py: Python<'_>,
    body: &PyRigidBody,
    duration: f64,
    dt: f64,
    z_start: &Bound<'_, PyAny>,
    z_end: &Bound<'_, PyAny>,
    zmp: &Bound<'_, PyAny>,
    theta0: f64,
    phi0: f64,
    theta_dot0: f64,
    phi_dot0: f64,
    angular_velocity: &str,
    polygon: Option<&Bound<'_, PyAny>>,
) -> PyResult<Trajectory> {
    // The caps first: nothing below allocates more than a few knots before them.
    check_plan_size(duration, dt)?;
    let m = model(angular_velocity)?;
    let k = knots("zmp", zmp)?;
    let bounds = "(position, velocity, acceleration)";
    let z_start = numbers::<3>("z_start", z_start, bounds)?;
    let z_end = numbers::<3>("z_end", z_end, bounds)?;
    let poly = match polygon.filter(|p| !p.is_none()) {
        Some(p) => {
            let [a, b, c, d] = numbers::<4>("polygon", p, "(x_min, x_max, y_min, y_max)")?;
            SupportPolygon::new(a, b, c, d).map_err(err)?
        }
        None => DEFAULT_SOLE,
    };
    for (v, n) in [
        (theta0, "theta0"),
        (phi0, "phi0"),
        (theta_dot0, "theta_dot0"),
        (phi_dot0, "phi_dot0"),
    ] {
        if !v.is_finite() {
            return Err(err(format_args!("{n} must be finite")));
        }
    }
    if !(0.0..=ezr_core::support::MAX_ZENITH).contains(&theta0) {
        return Err(err(format_args!(
            "theta0 = {theta0} rad: allowed [0, {}] rad",
            ezr_core::support::MAX_ZENITH
        )));
    }
    let (z0, z1) = (boundary("z_start", z_start)?, boundary("z_end", z_end)?);
    let b = body.inner;
    let cols = py.detach(move || -> Result<Columns, String> {
        let q = Quintic::new(duration, z0, z1).map_err(|e| e.to_string())?;
        let zmp = ZmpKnots::new(&k, &poly).map_err(|e| e.to_string())?;
        let sp = SupportPhase::new(duration, ZSchedule::single(q), zmp, poly, b.gravity())
            .map_err(|e| e.to_string())?;
        let tilt = tilt_from_angles(&Angles {
            theta: theta0,
            phi: phi0,
            theta_dot: theta_dot0,
            phi_dot: phi_dot0,
            ..Angles::default()
        });
        let mut plan = Plan::<1>::new(
            dt,
            m,
            SupportState {
                s: tilt.s,
                sd: tilt.sd,
            },
            phi0,
            b.gravity(),
        )
        .map_err(|e| e.to_string())?;
        plan.push(Phase {
            kind: PhaseKind::Support {
                foot: Foot::Right,
                foothold: [0.0; 3],
                phase: sp,
            },
            feet: [FootMotion::Planted([0.0; 3]); 2],
        })
        .map_err(|e| e.to_string())?;
        let mut p = Planner::new(b, plan).map_err(|e| e.to_string())?;
        collect(&mut p, true).map_err(|e| e.to_string())
    });
    to_py(py, cols.map_err(err)?, None)
}

fn run_plan<const N: usize>(b: RigidBody, plan: Plan<N>) -> Result<Columns, String> {
    Ok(run_plan_orbit(b, plan)?.0)
}

fn run_plan_orbit<const N: usize>(
    b: RigidBody,
    plan: Plan<N>,
) -> Result<(Columns, OrbitStats), String> {
    let mut p = Planner::new(b, plan).map_err(|e| e.to_string())?;
    let c = collect(&mut p, false).map_err(|e| e.to_string())?;
    Ok((c, *p.orbit_stats()))
}

fn jump_columns(b: RigidBody, p: VerticalJumpParams) -> Result<Columns, String> {
    // The plans of every front end hold GAIT_PHASES phases: cycles 1 to MAX_CYCLES. The
    // builder checks the counts, durations and samples before planning.
    run_plan(
        b,
        gait::vertical_jumps::<GAIT_PHASES>(&b, &p).map_err(|e| e.to_string())?,
    )
}

#[allow(clippy::too_many_arguments)]
fn jump_params(
    base: VerticalJumpParams,
    flight_time: Option<f64>,
    support_time: Option<f64>,
    cycles: Option<&Bound<'_, PyAny>>,
    dt: Option<f64>,
    z_stand: Option<f64>,
    crouch_depth: Option<f64>,
    foot_clearance: Option<f64>,
    landing_load: Option<f64>,
    support_foot: &str,
    angular_velocity: &str,
) -> PyResult<VerticalJumpParams> {
    Ok(VerticalJumpParams {
        flight_time: flight_time.unwrap_or(base.flight_time),
        support_time: support_time.unwrap_or(base.support_time),
        cycles: opt_count("cycles", cycles, MAX_CYCLES)?.unwrap_or(base.cycles),
        dt: dt.unwrap_or(base.dt),
        z_stand: z_stand.unwrap_or(base.z_stand),
        crouch_depth: crouch_depth.unwrap_or(base.crouch_depth),
        foot_clearance: foot_clearance.unwrap_or(base.foot_clearance),
        landing_load: landing_load.unwrap_or(base.landing_load),
        foot: foot(support_foot)?,
        model: model(angular_velocity)?,
        ..base
    })
}

/// The paper's one-legged vertical jumping: crouch, push, then ``cycles`` × (flight,
/// support), rising to stand at the end. Defaults: flight_time 0.12 s, support_time 0.75 s,
/// cycles 5 (1 to 31), dt 0.001 s (1e-5 to 0.1 s), z_stand 0.80 m, crouch_depth 0.06 m,
/// foot_clearance 0.02 m (the sole lands at rest), rest_time 0.35 s, push_time 0.20 s,
/// landing_load 0 (0 to 1: the share of the weight the ground carries at each planned
/// touchdown; 0 is the paper's free-fall landing). ZMP reference (0, 0). The
/// plan lasts at most 600 s and yields at most 1e7 samples. Raises EzrError.
#[pyfunction]
#[pyo3(signature = (body, *, flight_time = None, support_time = None, cycles = None, dt = None, z_stand = None, crouch_depth = None, foot_clearance = None, rest_time = None, push_time = None, landing_load = None, support_foot = "right", angular_velocity = "twist_free"))]
#[allow(clippy::too_many_arguments)]
fn plan_jump(
    py: Python<'_>,
    body: &PyRigidBody,
    flight_time: Option<f64>,
    support_time: Option<f64>,
    cycles: Option<&Bound<'_, PyAny>>,
    dt: Option<f64>,
    z_stand: Option<f64>,
    crouch_depth: Option<f64>,
    foot_clearance: Option<f64>,
    rest_time: Option<f64>,
    push_time: Option<f64>,
    landing_load: Option<f64>,
    support_foot: &str,
    angular_velocity: &str,
) -> PyResult<Trajectory> {
    let base = VerticalJumpParams::paper();
    let mut p = jump_params(
        base,
        flight_time,
        support_time,
        cycles,
        dt,
        z_stand,
        crouch_depth,
        foot_clearance,
        landing_load,
        support_foot,
        angular_velocity,
    )?;
    p.rest_time = rest_time.unwrap_or(base.rest_time);
    p.push_time = push_time.unwrap_or(base.push_time);
    let b = body.inner;
    let c = py.detach(move || jump_columns(b, p)).map_err(err)?;
    to_py(py, c, None)
}

/// Hopping in place: repeated one-legged hops with a short bouncing support. Defaults:
/// flight_time 0.12 s, support_time 0.25 s, cycles 8 (1 to 31), dt 0.001 s (1e-5 to
/// 0.1 s), landing_load 1 (0 to 1: the share of the weight the ground carries at each
/// planned touchdown, here all of it; 0 lands at free fall, as the paper's jump). The plan lasts at most 600 s and yields at most 1e7 samples. Raises EzrError.
#[pyfunction]
#[pyo3(signature = (body, *, flight_time = None, support_time = None, cycles = None, dt = None, z_stand = None, crouch_depth = None, foot_clearance = None, landing_load = None, support_foot = "right", angular_velocity = "twist_free"))]
#[allow(clippy::too_many_arguments)]
fn plan_hop(
    py: Python<'_>,
    body: &PyRigidBody,
    flight_time: Option<f64>,
    support_time: Option<f64>,
    cycles: Option<&Bound<'_, PyAny>>,
    dt: Option<f64>,
    z_stand: Option<f64>,
    crouch_depth: Option<f64>,
    foot_clearance: Option<f64>,
    landing_load: Option<f64>,
    support_foot: &str,
    angular_velocity: &str,
) -> PyResult<Trajectory> {
    let p = jump_params(
        VerticalJumpParams::hopping(),
        flight_time,
        support_time,
        cycles,
        dt,
        z_stand,
        crouch_depth,
        foot_clearance,
        landing_load,
        support_foot,
        angular_velocity,
    )?;
    let b = body.inner;
    let c = py.detach(move || jump_columns(b, p)).map_err(err)?;
    to_py(py, c, None)
}

/// Periodic running with alternating feet. A stride is one support plus one flight;
/// stride_length (m) is the distance between consecutive footholds, lateral_offset (m)
/// between the feet's centre lines, foot_height (m) the swing lift, touchdown_speed (m/s) the
/// landing sole's downward speed at touchdown, z_nominal (m) the CoM height at touchdown and
/// lift-off. strides: 1 to 32 (default 10); dt: 1e-5 to 0.1 s; the run lasts at most 600 s
/// and yields at most 1e7 samples. ``report`` holds the lift-off error and the
/// stride-to-stride deviation. Raises EzrError (e.g. when the periodic ZMP leaves the sole).
#[pyfunction]
#[pyo3(signature = (body, *, strides = None, stride_length = 0.30, flight_time = 0.08, support_time = 0.20, foot_height = 0.06, touchdown_speed = 0.3, lateral_offset = 0.16, z_nominal = 0.78, first_foot = "right", dt = 0.001, angular_velocity = "twist_free"))]
#[allow(clippy::too_many_arguments)]
fn plan_run(
    py: Python<'_>,
    body: &PyRigidBody,
    strides: Option<&Bound<'_, PyAny>>,
    stride_length: f64,
    flight_time: f64,
    support_time: f64,
    foot_height: f64,
    touchdown_speed: f64,
    lateral_offset: f64,
    z_nominal: f64,
    first_foot: &str,
    dt: f64,
    angular_velocity: &str,
) -> PyResult<Trajectory> {
    let strides =
        opt_count("strides", strides, MAX_STRIDES)?.unwrap_or(RunParams::default().strides);
    let p = RunParams {
        strides,
        stride_length,
        flight_time,
        support_time,
        foot_height,
        touchdown_speed,
        lateral_offset,
        z_nominal,
        first_foot: foot(first_foot)?,
        dt,
        model: model(angular_velocity)?,
        sole: DEFAULT_SOLE,
    };
    let b = body.inner;
    let ((c, orbit), rep) = py
        .detach(move || -> Result<_, String> {
            // The builder checks the counts, durations and samples before planning.
            let (plan, rep) = gait::run::<GAIT_PHASES>(&b, &p).map_err(|e| e.to_string())?;
            Ok((run_plan_orbit(b, plan)?, rep))
        })
        .map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("liftoff_position_error_m", orbit.liftoff_position)?;
    d.set_item("liftoff_velocity_error_mps", orbit.liftoff_velocity)?;
    d.set_item("touchdown_position_error_m", orbit.touchdown_position)?;
    d.set_item("touchdown_velocity_error_mps", orbit.touchdown_velocity)?;
    d.set_item("shooting_residual", rep.shooting_residual)?;
    d.set_item("speed_mps", rep.speed)?;
    d.set_item("zmp_right", rep.zmp_right.to_vec())?;
    d.set_item("zmp_left", rep.zmp_left.to_vec())?;
    d.set_item("touchdown", rep.touchdown.to_vec())?;
    d.set_item("liftoff", rep.liftoff.to_vec())?;
    d.set_item("integrations", rep.integrations)?;
    to_py(py, c, Some(("report", d.unbind())))
}

/// One command of a timeline given from Python: `(t, gait)` or `(t, gait, params)`.
fn command_item(i: usize, item: &Bound<'_, PyAny>) -> PyResult<(f64, GaitCommand)> {
    let what = "(t, gait) or (t, gait, params)";
    let name = format!("commands[{i}]");
    let parts = items(&name, item, 3, what)?
        .filter(|p| p.len() >= 2)
        .ok_or_else(|| err(format_args!("{name} must be {what}, got {}", show(item))))?;
    let t: f64 = parts[0].extract().map_err(|_| {
        err(format_args!(
            "{name}: t must be a number (s), got {}",
            show(&parts[0])
        ))
    })?;
    let gait: String = parts[1].extract().map_err(|_| {
        err(format_args!(
            "{name}: gait must be \"stand\", \"run\", \"jump\" or \"hop\", got {}",
            show(&parts[1])
        ))
    })?;
    let params = match parts.get(2) {
        None => None,
        Some(p) if p.is_none() => None,
        Some(p) => Some(p.cast::<PyDict>().map_err(|_| {
            err(format_args!(
                "{name}: params must be a dict, got {}",
                show(p)
            ))
        })?),
    };
    let mut spec = ezr_rt::commands::CommandSpec::default();
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                err(format_args!(
                    "{name}: params keys must be strings, got {}",
                    show(&k)
                ))
            })?;
            let x: f64 = v.extract().map_err(|_| {
                err(format_args!(
                    "{name}: params[{key:?}] must be a number, got {}",
                    show(&v)
                ))
            })?;
            match key.as_str() {
                "speed" => spec.speed = Some(x),
                "yaw_rate" => spec.yaw_rate = Some(x),
                "lateral_speed" => spec.lateral_speed = Some(x),
                "flight_time" => spec.flight_time = Some(x),
                "count" => {
                    if !(x.fract() == 0.0 && x >= 0.0 && x <= u32::MAX as f64) {
                        return Err(err(format_args!(
                            "{name}: params[\"count\"] = {x}: allowed a whole number >= 1"
                        )));
                    }
                    spec.count = Some(x as u32);
                }
                other => {
                    return Err(err(format_args!(
                        "{name}: no parameter {other:?} (allowed \"speed\", \"yaw_rate\", \"lateral_speed\", \"flight_time\", \"count\")"
                    )));
                }
            }
        }
    }
    let c = ezr_rt::commands::gait_command(&gait, &spec)
        .map_err(|e| err(format_args!("{name}: {e}")))?;
    Ok((t, c))
}

/// A command timeline given from Python: a sequence of `(t, gait[, params])`.
fn timeline_arg(commands: &Bound<'_, PyAny>) -> PyResult<CommandTimeline> {
    let what = "a sequence of (t, gait, params)";
    let list = items("commands", commands, MAX_COMMANDS + 1, what)?.ok_or_else(|| {
        err(format_args!(
            "commands must be {what}, got {}",
            show(commands)
        ))
    })?;
    if list.len() > MAX_COMMANDS {
        return Err(err(format_args!(
            "commands: more than {MAX_COMMANDS}: allowed 0 to {MAX_COMMANDS}"
        )));
    }
    let mut timeline = CommandTimeline::new();
    for (i, item) in list.iter().enumerate() {
        let (t, c) = command_item(i, item)?;
        timeline
            .push(t, c)
            .map_err(|e| err(format_args!("commands[{i}]: {e}")))?;
    }
    Ok(timeline)
}

fn limit_code(l: Option<Limit>) -> i8 {
    match l {
        None => 0,
        Some(Limit::SpeedClamped { .. }) => 1,
        Some(Limit::StopDeferred) => 2,
        Some(Limit::NoFeasibleStride { .. }) => 3,
        Some(Limit::FlightTimeClamped { .. }) => 4,
        Some(Limit::YawRateClamped { .. }) => 5,
        Some(Limit::LateralSpeedClamped { .. }) => 6,
    }
}

/// A command's code (0 stand, 1 run, 2 jump, 3 hop), speed (m/s), yaw rate (rad/s),
/// flight time (s) and lateral speed (m/s).
fn command_code(c: GaitCommand) -> (i8, f64, f64, f64, f64) {
    match c {
        GaitCommand::Stand => (0, 0.0, 0.0, 0.0, 0.0),
        GaitCommand::Run {
            speed,
            yaw_rate,
            lateral_speed,
        } => (1, speed, yaw_rate, 0.0, lateral_speed),
        GaitCommand::Jump { flight_time, .. } => (2, 0.0, 0.0, flight_time, 0.0),
        GaitCommand::Hop { flight_time, .. } => (3, 0.0, 0.0, flight_time, 0.0),
    }
}

/// Plan a timeline of commands tick by tick with the gait sequencer (ezr_core::sequencer),
/// from standing at rest on both feet (sole centres at y = ±stance_width/2, the CoM
/// stand_height above their midpoint, the origin).
///
/// commands: a sequence of ``(t, gait)`` or ``(t, gait, params)``, t in s (finite, >= 0,
/// non-decreasing), gait "stand", "run" with params ``{"speed": m/s, "yaw_rate": rad/s,
/// "lateral_speed": m/s}`` (speed >= 0, above max_speed it runs at max_speed, limit 1;
/// yaw_rate default 0, positive to the left, beyond 0.6 rad/s it turns at that, limit 5;
/// lateral_speed default 0, positive to the left, beyond (stance_width - sole width) /
/// (support_time + flight_time) it drifts at that, limit 6), "jump" or "hop" with ``{"flight_time": s,
/// "count": n}`` (flight_time > 0, above the shape's longest, 0.2 s, it flies that, limit
/// 4; count >= 1, default 1: from standing, on the right foot, then standing again);
/// at most 64. A command is given at the tick nearest its time and applies from the next
/// phase boundary where it is feasible. duration (s): default 5 s after the last command
/// (and after a last jump or hop, the bound of its jumps from standing back to standing).
/// The arrays are plan_run's (t, phase: 0 support / 1 flight / 2 stand, support_foot, com,
/// ..., zmp, zmp_world, heading, feet_yaw) and per tick: requested, applied (int8, 0 stand
/// / 1 run / 2 jump / 3 hop), requested_speed, applied_speed (m/s), requested_yaw_rate,
/// applied_yaw_rate (rad/s), requested_flight_time, applied_flight_time (s),
/// requested_lateral_speed, applied_lateral_speed (m/s; applied is the newest designed
/// phase's), limit (int8: 0 none, 1 speed clamped, 2 stop deferred, 3 no feasible stride,
/// 4 flight time clamped, 5 yaw rate clamped, 6 lateral speed clamped) and
/// zmp_clamped (int8, 1 where the planner clamped the ZMP to its polygon). ``report``:
/// touchdown and lift-off errors against the designs (m, m/s), strides, zmp_clamped_ticks,
/// ended_at_rest (the last sample standing with the CoM slower than 1 mm/s). Raises
/// EzrError naming the command or parameter out of range.
#[pyfunction]
#[pyo3(signature = (body, commands, *, dt = 0.001, duration = None, stance_width = None, stand_height = None, support_time = None, flight_time = None, z_nominal = None, zmp_margin = None, max_speed = None, first_foot = "right", angular_velocity = "twist_free"))]
#[allow(clippy::too_many_arguments)]
fn plan_commands(
    py: Python<'_>,
    body: &PyRigidBody,
    commands: &Bound<'_, PyAny>,
    dt: f64,
    duration: Option<f64>,
    stance_width: Option<f64>,
    stand_height: Option<f64>,
    support_time: Option<f64>,
    flight_time: Option<f64>,
    z_nominal: Option<f64>,
    zmp_margin: Option<f64>,
    max_speed: Option<f64>,
    first_foot: &str,
    angular_velocity: &str,
) -> PyResult<Trajectory> {
    let mut timeline = timeline_arg(commands)?;
    let d = SequencerParams::default();
    let p = SequencerParams {
        dt,
        model: model(angular_velocity)?,
        stance_width: stance_width.unwrap_or(d.stance_width),
        stand_height: stand_height.unwrap_or(d.stand_height),
        support_time: support_time.unwrap_or(d.support_time),
        flight_time: flight_time.unwrap_or(d.flight_time),
        z_nominal: z_nominal.unwrap_or(d.z_nominal),
        zmp_margin: zmp_margin.unwrap_or(d.zmp_margin),
        max_speed: max_speed.unwrap_or(d.max_speed),
        first_foot: foot(first_foot)?,
        ..d
    };
    let extra = timeline
        .commands()
        .last()
        .map_or(0.0, |(_, c)| p.jumps_duration(c));
    let duration = duration.unwrap_or(timeline.last_time() + 5.0 + extra);
    check_plan_size(duration, dt)?;
    let b = body.inner;
    let ticks = (duration / dt).round() as usize;
    let (c, extra, report) = py
        .detach(move || -> Result<_, String> {
            let mut s = Sequencer::new(b, p).map_err(|e| e.to_string())?;
            let mut col = Collector::new(ticks + 1, false);
            let mut req = Vec::with_capacity(ticks + 1);
            let mut app = Vec::with_capacity(ticks + 1);
            let mut req_v = Vec::with_capacity(ticks + 1);
            let mut app_v = Vec::with_capacity(ticks + 1);
            let mut req_w = Vec::with_capacity(ticks + 1);
            let mut app_w = Vec::with_capacity(ticks + 1);
            let mut req_f = Vec::with_capacity(ticks + 1);
            let mut app_f = Vec::with_capacity(ticks + 1);
            let mut req_u = Vec::with_capacity(ticks + 1);
            let mut app_u = Vec::with_capacity(ticks + 1);
            let mut lim = Vec::with_capacity(ticks + 1);
            let mut clamped = Vec::with_capacity(ticks + 1);
            // The foot landing after a flight: the next phase's (the plan holds it).
            let landing = |s: &Sequencer, x: &Sample| match s
                .planner()
                .plan()
                .phase(x.phase_index + 1)
                .map(|p| &p.kind)
            {
                Some(PhaseKind::Support { foot, .. }) => *foot,
                _ => Foot::Right,
            };
            let mut record = |s: &Sequencer| {
                let x = s.current();
                col.push(x, landing(s, x));
                let st = s.status();
                let (rc, rv, rw, rf, ru) = command_code(st.requested);
                let (ac, av, aw, af, au) = command_code(st.applied);
                req_u.push(ru);
                app_u.push(au);
                req.push(rc);
                req_v.push(rv);
                req_w.push(rw);
                app_w.push(aw);
                req_f.push(rf);
                app.push(ac);
                app_v.push(av);
                app_f.push(af);
                lim.push(limit_code(st.limit));
                clamped.push(x.zmp_clamped as i8);
            };
            record(&s);
            for k in 0..ticks {
                // The command due at the tick nearest its time.
                if let Some(c) = timeline.due((k as f64 + 0.5) * dt) {
                    s.command(c).map_err(|e| e.to_string())?;
                }
                s.advance([0.0; 2]).map_err(|e| e.to_string())?;
                record(&s);
            }
            let last = *s.current();
            let at_rest =
                last.phase == Some(PhaseLabel::Stand) && last.com.v.iter().all(|v| v.abs() < 1e-3);
            let n_clamped = clamped.iter().filter(|&&c| c != 0).count();
            let extra = (
                req, app, req_v, app_v, req_w, app_w, req_f, app_f, req_u, app_u, lim, clamped,
            );
            Ok((
                col.finish(),
                extra,
                (*s.planner().orbit_stats(), at_rest, n_clamped),
            ))
        })
        .map_err(err)?;
    let mut c = c;
    let (req, app, req_v, app_v, req_w, app_w, req_f, app_f, req_u, app_u, lim, clamped) = extra;
    c.f.push(("requested_speed", 1, req_v));
    c.f.push(("applied_speed", 1, app_v));
    c.f.push(("requested_yaw_rate", 1, req_w));
    c.f.push(("applied_yaw_rate", 1, app_w));
    c.f.push(("requested_flight_time", 1, req_f));
    c.f.push(("applied_flight_time", 1, app_f));
    c.f.push(("requested_lateral_speed", 1, req_u));
    c.f.push(("applied_lateral_speed", 1, app_u));
    c.i8s.push(("requested", req));
    c.i8s.push(("applied", app));
    c.i8s.push(("limit", lim));
    c.i8s.push(("zmp_clamped", clamped));
    let (orbit, at_rest, n_clamped) = report;
    let d = PyDict::new(py);
    d.set_item("strides", orbit.strides)?;
    d.set_item("touchdown_position_error_m", orbit.touchdown_position)?;
    d.set_item("touchdown_velocity_error_mps", orbit.touchdown_velocity)?;
    d.set_item("liftoff_position_error_m", orbit.liftoff_position)?;
    d.set_item("liftoff_velocity_error_mps", orbit.liftoff_velocity)?;
    d.set_item("zmp_clamped_ticks", n_clamped)?;
    d.set_item("ended_at_rest", at_rest)?;
    to_py(py, c, Some(("report", d.unbind())))
}

/// Run a scenario in rapier physics with the control block in the loop.
///
/// scenario: "jump" (the paper's one-legged vertical jump), "hop", "run" or "commands"
/// (below). robot: a role
/// file (TOML naming the URDF), default the shipped ezr_biped. planner: "ezr" (twist-free
/// angular velocity), "paper" (the paper's eq. 7), "point_mass" (the baseline that
/// ignores the angular-momentum rate) or "whole_body" (the point mass's CoM with the ZMP
/// of the planned whole-body motion). log: write an MCAP
/// file there, created before the run (the loop's topics /ezr/rt/* and /ezr/truth). Returns a Trajectory with, per tick: t (s, the plan's time: it jumps forward where a landing foot ended a flight early); phase (int8, planned 0 support /
/// 1 flight / 2 stand); support_foot (int8, planned, -1 none / 0 left / 1 right); com_ref, com (N×3,
/// planned and measured CoM, world, m); zmp_ref, zmp (N×2, planned and measured ZMP,
/// world, m, 0 where undefined) with zmp_ref_valid, zmp_valid (bool); "planned" is the
/// plan before any feedback moved it (no stabilizer correction); zmp_cmd (N×2, the ZMP
/// the planner was driven with: planned plus the ZMP stabilizer's correction), com_cmd
/// (N×3, the CoM target given to the IK); feet_ref (N×2×3, the planned sole centres);
/// foothold (N×3, the plan's stance sole centre, in a stand the origin of its ZMP between
/// the soles, world, m, 0 in flight); grf (N×2, measured
/// vertical force per foot [left, right], N); grf_ref (N, planned, N); base_rpy (N×3,
/// rad); q_ref, q (N×nq, rad); soles (N×2×3, measured sole centres, m); sole_yaw (N×2,
/// measured sole headings, rad); angular_momentum (N×3, the simulated whole body's about
/// its CoM, world axes, kg·m²/s). ``metrics`` is a
/// dict: fell, flights, flights_planned, flight_durations_s, flight_time_error_max_s (None
/// when the detected and planned flight counts differ),
/// zmp_inside_fraction (information only: it cannot fail while a foot is flat),
/// torso_roll_peak_deg, torso_pitch_peak_deg,
/// backward_drift_per_jump_m (largest over the jumps, positive backwards),
/// lateral_drift_per_jump_m, speed_mps (the measured CoM's mean horizontal speed from the
/// first measured lift-off to the last, m/s; None with fewer than two flights),
/// duration_s, stop_reason, ik_budget_exhausted; and the
/// tracking metrics (see ezr_sim::tracking): support_samples, zmp_error_rms_m,
/// zmp_error_max_m, tipping_fraction, com_error_rms_m, com_error_max_m, touchdowns (list
/// of {planned_t, foot, measured_t, placement_error_m, peak_force_bw,
/// planned_peak_force_bw}: the landing foot's largest vertical force from its touchdown
/// to the support phase's end, measured and planned, in body weights), touchdowns_missed,
/// touchdown_placement_error_max_m, touchdown_time_error_max_s,
/// touchdown_peak_force_max_bw (None where nothing was measured). Raises EzrError for a bad robot file
/// or scenario, OSError when the log cannot be written. Releases the GIL. ``zmp_gain``
/// (0 to 1, None: the control block's default 0.2) sets the ZMP stabilizer's gain; with 0
/// a vertical jump stays on the pole, where EZR and the point-mass baseline coincide.
/// ``strides`` (1 to 32), ``stride_length`` (m), ``support_time`` and ``flight_time`` (s)
/// shape the run (None: 10, 0.30, 0.20, 0.08); given for another scenario, EzrError. The
/// run lasts at most 600 s (``strides × (support_time + flight_time)``, checked before
/// anything is simulated). ``planner`` may also be spelt "point-mass", as on the command
/// line. ``torso``: "balanced" (roll and pitch turned so that the planned whole-body
/// motion has no angular momentum about its CoM in them), "upright", or None (the
/// scenario's default: balanced for every scenario; a run's about the legs' mean
/// momentum over a gait cycle). scenario "commands": a timeline of commanded gaits from
/// standing on the floor, ``commands`` as ``plan_commands`` takes it (None: the shipped
/// example, stand, run at 1.0 then 1.5 m/s turning left at 0.3 rad/s, stop, jump twice;
/// speeds and flight times scaled by √λ, yaw rates by 1/√λ); metrics then add
/// ended_standing and "commands", one dict per command: t, gait, speed, yaw_rate,
/// target_speed and target_yaw_rate (the command clamped to the robot's bounds: its run
/// shape's speed, 1.07 m/s · √λ, and 0.45 m/s² of centripetal acceleration),
/// measured_speed_mps (over the strides from
/// the first within 10 % of the target speed), heading_change_rad and
/// measured_heading_change_rad (the target yaw rate over those strides, and the measured
/// CoM path's turn), lateral_speed, target_lateral_speed and measured_lateral_speed_mps
/// (across the plan's heading over those strides; drifting, they start at the first gait
/// cycle within 10 % of the target lateral speed too), transition_s, flight_time, count, flights, measured_flight_time_s,
/// and the tracking over its span (zmp_error_rms_m, tipping_fraction, com_error_rms_m;
/// None where nothing was measured). ``live`` (commands only): each command reaches the
/// servo at its time and the gait is designed as they arrive, the torso balanced tick by
/// tick, as over the real-time loop's gait service (``ezr-rt command``), instead of the
/// whole timeline planned before the first tick.
#[pyfunction]
#[pyo3(signature = (scenario, robot = None, planner = "ezr", log = None, zmp_gain = None, strides = None, stride_length = None, support_time = None, flight_time = None, torso = None, commands = None, live = false))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    scenario: &str,
    robot: Option<std::path::PathBuf>,
    planner: &str,
    log: Option<std::path::PathBuf>,
    zmp_gain: Option<f64>,
    strides: Option<&Bound<'_, PyAny>>,
    stride_length: Option<f64>,
    support_time: Option<f64>,
    flight_time: Option<f64>,
    torso: Option<&str>,
    commands: Option<&Bound<'_, PyAny>>,
    live: bool,
) -> PyResult<Trajectory> {
    if live && scenario != "commands" {
        return Err(err(format_args!(
            "live applies to the \"commands\" scenario only"
        )));
    }
    let timeline = match commands {
        Some(c) if scenario == "commands" => Some(timeline_arg(c)?),
        Some(_) => {
            return Err(err(format_args!(
                "commands applies to the \"commands\" scenario only"
            )));
        }
        None => None,
    };
    let torso = match torso {
        None => None,
        Some("balanced") => Some(ezr_sim::scenario::Torso::Balanced),
        Some("upright") => Some(ezr_sim::scenario::Torso::Upright),
        Some("causal") => Some(ezr_sim::scenario::Torso::Causal),
        Some(other) => {
            return Err(err(format_args!(
                "torso = {other:?}: allowed \"balanced\", \"upright\", \"causal\" or None"
            )));
        }
    };
    if let Some(g) = zmp_gain {
        if !(0.0..=1.0).contains(&g) {
            return Err(err(format_args!("zmp_gain = {g}: allowed 0 to 1")));
        }
    }
    use ezr_sim::scenario::{Config, PlannerKind, RunShape, Scenario};
    let sc = match scenario {
        "jump" => Scenario::Jump,
        "hop" => Scenario::Hop,
        "run" => Scenario::Run,
        "commands" => Scenario::Commands,
        other => {
            return Err(err(format_args!(
                "scenario = {other:?}: allowed \"jump\", \"hop\", \"run\" or \"commands\""
            )));
        }
    };
    let pk = match planner {
        "ezr" => PlannerKind::Ezr,
        "paper" => PlannerKind::EzrPaper,
        "whole_body" | "whole-body" => PlannerKind::WholeBody,
        "point_mass" | "point-mass" => PlannerKind::PointMass,
        other => {
            return Err(err(format_args!(
                "planner = {other:?}: allowed \"ezr\", \"paper\", \"point_mass\" (or \"point-mass\") or \"whole_body\""
            )));
        }
    };
    let strides = opt_count("strides", strides, MAX_STRIDES)?;
    let shape = RunShape::default()
        .with(sc, strides, stride_length, support_time, flight_time)
        .map_err(|name| err(format_args!("{name} applies to the \"run\" scenario only")))?;
    // The run's shape and the caps on its duration before anything is loaded or simulated
    // (the simulation runs the plan to its end, with the GIL released).
    shape.check(Config::new(sc).dt).map_err(err)?;
    let dirs = package_dirs(py);
    let out = py.detach(move || -> Result<_, String> {
        let model = load_robot(robot.as_deref(), &dirs)?;
        let mut cfg = Config {
            planner: pk,
            ..Config::for_robot(sc, &model).map_err(|e| format!("robot set-up: {e}"))?
        };
        // The robot's scaled run with the values given replacing its own.
        cfg.run = cfg
            .run
            .with(sc, strides, stride_length, support_time, flight_time)
            .unwrap_or(shape);
        if let Some(g) = zmp_gain {
            cfg.control.zmp.gain = g;
        }
        if let Some(t) = torso {
            cfg.torso = t;
        }
        cfg.live = live;
        if let Some(t) = timeline {
            cfg.commands = t;
        }
        let opts = ezr_sim::scenario::RunOptions {
            log,
            ..Default::default()
        };
        match ezr_sim::scenario::simulate_with(&model, &cfg, &opts, &mut |_| {}) {
            Ok((m, recs)) => Ok(Ok((m, recs, model.nq))),
            // The log's file could not be created or written: an OSError naming the path.
            Err(ezr_sim::scenario::ScenarioError::Log(e)) => Ok(Err(e)),
            Err(e) => Err(e.to_string()),
        }
    });
    let (m, recs, nq) = out
        .map_err(err)?
        .map_err(pyo3::exceptions::PyOSError::new_err)?;
    let n = recs.len();
    let mut c = Columns {
        n,
        ..Columns::default()
    };
    let col = |f: &dyn Fn(&ezr_sim::scenario::Record) -> Vec<f64>| -> Vec<f64> {
        recs.iter().flat_map(f).collect()
    };
    c.f.push(("t", 1, col(&|r| vec![r.t])));
    c.f.push(("com_ref", 3, col(&|r| r.com_ref.to_vec())));
    c.f.push(("com", 3, col(&|r| r.measured.com.to_vec())));
    c.f.push((
        "zmp_ref",
        2,
        col(&|r| r.zmp_ref.unwrap_or_default().to_vec()),
    ));
    c.f.push((
        "zmp",
        2,
        col(&|r| r.measured.zmp.unwrap_or_default().to_vec()),
    ));
    c.f.push((
        "zmp_cmd",
        2,
        col(&|r| r.zmp_cmd.unwrap_or_default().to_vec()),
    ));
    c.f.push(("com_cmd", 3, col(&|r| r.com_cmd.to_vec())));
    c.f.push((
        "feet_ref",
        6,
        col(&|r| r.feet_ref.iter().flatten().copied().collect()),
    ));
    c.f.push((
        "foothold",
        3,
        col(&|r| r.stance_sole.unwrap_or_default().to_vec()),
    ));
    c.f.push(("sole_yaw", 2, col(&|r| r.sole_yaw.to_vec())));
    c.f.push((
        "angular_momentum",
        3,
        col(&|r| r.measured.angular_momentum.to_vec()),
    ));
    c.f.push((
        "grf",
        2,
        col(&|r| vec![r.measured.feet[0].force_z, r.measured.feet[1].force_z]),
    ));
    c.f.push(("grf_ref", 1, col(&|r| vec![r.grf_ref])));
    c.f.push(("base_rpy", 3, col(&|r| r.measured.base_rpy.to_vec())));
    c.f.push(("q_ref", nq, col(&|r| r.q_ref.clone())));
    c.f.push(("q", nq, col(&|r| r.measured.q.clone())));
    c.f.push((
        "soles",
        6,
        col(&|r| r.soles.iter().flatten().copied().collect()),
    ));
    c.i8s.push((
        "phase",
        recs.iter()
            .map(|r| match r.phase {
                Some(PhaseLabel::Flight) => 1i8,
                Some(PhaseLabel::Stand) => 2,
                Some(PhaseLabel::Support) | None => 0,
            })
            .collect(),
    ));
    c.i8s.push((
        "support_foot",
        recs.iter()
            .map(|r| r.support_foot.map_or(-1, |f| f.index() as i8))
            .collect(),
    ));
    let d = PyDict::new(py);
    d.set_item("fell", m.fell)?;
    d.set_item("flights", m.flights)?;
    d.set_item("flights_planned", m.flights_planned)?;
    d.set_item("flight_durations_s", m.flight_durations.clone())?;
    d.set_item("flight_time_error_max_s", m.flight_time_error_max_s)?;
    d.set_item("zmp_inside_fraction", m.zmp_inside_fraction)?;
    d.set_item("torso_roll_peak_deg", m.torso_roll_peak_deg)?;
    d.set_item("torso_pitch_peak_deg", m.torso_pitch_peak_deg)?;
    d.set_item("backward_drift_per_jump_m", m.backward_drift_per_jump_m)?;
    d.set_item("lateral_drift_per_jump_m", m.lateral_drift_per_jump_m)?;
    d.set_item("speed_mps", m.speed_mps)?;
    d.set_item("duration_s", m.duration_s)?;
    d.set_item("stop_reason", m.stop_reason.clone())?;
    d.set_item("ik_budget_exhausted", m.ik_budget_exhausted)?;
    let tr = &m.tracking;
    d.set_item("support_samples", tr.support_samples)?;
    d.set_item("zmp_error_rms_m", tr.zmp_error_rms_m)?;
    d.set_item("zmp_error_max_m", tr.zmp_error_max_m)?;
    d.set_item("tipping_fraction", tr.tipping_fraction)?;
    d.set_item("com_error_rms_m", tr.com_error_rms_m)?;
    d.set_item("com_error_max_m", tr.com_error_max_m)?;
    d.set_item("touchdowns_missed", tr.touchdowns_missed)?;
    d.set_item(
        "touchdown_placement_error_max_m",
        tr.touchdown_placement_error_max_m,
    )?;
    d.set_item("touchdown_time_error_max_s", tr.touchdown_time_error_max_s)?;
    d.set_item(
        "touchdown_peak_force_max_bw",
        tr.touchdown_peak_force_max_bw,
    )?;
    let tds = PyList::empty(py);
    for td in &tr.touchdowns {
        let e = PyDict::new(py);
        e.set_item("planned_t", td.planned_t)?;
        e.set_item("foot", td.foot)?;
        e.set_item("measured_t", td.measured_t)?;
        e.set_item("placement_error_m", td.placement_error_m)?;
        e.set_item("peak_force_bw", td.peak_force_bw)?;
        e.set_item("planned_peak_force_bw", td.planned_peak_force_bw)?;
        tds.append(e)?;
    }
    d.set_item("touchdowns", tds)?;
    d.set_item("ended_standing", m.ended_standing)?;
    let cmds = PyList::empty(py);
    for r in &m.command_results {
        let e = PyDict::new(py);
        e.set_item("t", r.t)?;
        e.set_item("gait", r.gait)?;
        e.set_item("speed", r.speed)?;
        e.set_item("yaw_rate", r.yaw_rate)?;
        e.set_item("target_speed", r.target.0)?;
        e.set_item("target_yaw_rate", r.target.1)?;
        e.set_item("heading_change_rad", r.heading_change_rad)?;
        e.set_item("measured_heading_change_rad", r.measured_heading_change_rad)?;
        e.set_item("lateral_speed", r.lateral_speed)?;
        e.set_item("target_lateral_speed", r.target_lateral_speed)?;
        e.set_item("measured_lateral_speed_mps", r.measured_lateral_speed_mps)?;
        e.set_item("measured_speed_mps", r.measured_speed_mps)?;
        e.set_item("transition_s", r.transition_s)?;
        e.set_item("flight_time", r.flight_time)?;
        e.set_item("count", r.count)?;
        e.set_item("flights", r.flights)?;
        e.set_item("measured_flight_time_s", r.measured_flight_time_s)?;
        e.set_item("zmp_error_rms_m", r.tracking.zmp_error_rms_m)?;
        e.set_item("tipping_fraction", r.tracking.tipping_fraction)?;
        e.set_item("com_error_rms_m", r.tracking.com_error_rms_m)?;
        cmds.append(e)?;
    }
    d.set_item("commands", cmds)?;
    let t = to_py(py, c, Some(("metrics", d.unbind())))?;
    // Boolean validity masks and the soles as N×2×3.
    let arrays = t.arrays.bind(py);
    let zr: Vec<bool> = recs.iter().map(|r| r.zmp_ref.is_some()).collect();
    let zm: Vec<bool> = recs.iter().map(|r| r.measured.zmp.is_some()).collect();
    arrays.set_item("zmp_ref_valid", PyArray1::from_vec(py, zr))?;
    arrays.set_item("zmp_valid", PyArray1::from_vec(py, zm))?;
    for key in ["soles", "feet_ref"] {
        if let Some(s) = arrays.get_item(key)? {
            arrays.set_item(key, s.call_method1("reshape", ((n, 2, 3),))?)?;
        }
    }
    Ok(t)
}

/// Where `package://` URIs of role files are also looked for: the `cmeel.prefix/share`
/// directory of every `sys.path` entry that has one (where `pip install
/// example-robot-data` and other cmeel packages put ROS packages).
fn package_dirs(py: Python<'_>) -> Vec<std::path::PathBuf> {
    let paths: Vec<String> = py
        .import("sys")
        .and_then(|sys| sys.getattr("path"))
        .and_then(|p| p.extract())
        .unwrap_or_default();
    paths
        .into_iter()
        .map(|p| std::path::Path::new(&p).join("cmeel.prefix").join("share"))
        .filter(|d| d.is_dir())
        .collect()
}

/// The robot of a role file (`None`: the shipped default), `package://` URIs resolved
/// through the environment and `dirs`.
fn load_robot(
    path: Option<&std::path::Path>,
    dirs: &[std::path::PathBuf],
) -> Result<ezr_rt::robot::RobotModel, String> {
    match path {
        Some(p) => ezr_rt::robot::RobotModel::from_role_file_in(p, dirs),
        None => ezr_rt::robot::RobotModel::default_robot(),
    }
    .map_err(|e| e.to_string())
}

/// Check a robot for EZR without simulating it: its set-up (mass, CoM, reachable CoM
/// heights, the start posture with each leg joint's margin to its limits), the gaits
/// scaled to it and whether each is feasible (the reason when not). `robot`: a role file
/// (`None`: the shipped default robot); `package://` URIs are resolved through
/// `ROS_PACKAGE_PATH` and the environment's `cmeel.prefix/share` (pip's
/// example-robot-data).
#[pyfunction]
#[pyo3(signature = (robot = None))]
fn check_robot(py: Python<'_>, robot: Option<std::path::PathBuf>) -> PyResult<Py<PyDict>> {
    let dirs = package_dirs(py);
    let (model, c) = py
        .detach(move || -> Result<_, String> {
            let model = load_robot(robot.as_deref(), &dirs)?;
            let c = ezr_rt::task::check_robot(&model, 0.001)
                .map_err(|e| format!("robot set-up: {e}"))?;
            Ok((model, c))
        })
        .map_err(err)?;
    let s = &c.setup;
    let d = PyDict::new(py);
    d.set_item("name", &model.name)?;
    d.set_item("mass", model.mass)?;
    d.set_item("com", c.com.to_vec())?;
    d.set_item(
        "inertia",
        c.inertia.iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
    )?;
    d.set_item("leg_length", s.leg_length)?;
    d.set_item("hip_width", s.hip_width)?;
    d.set_item("foot_y", s.foot_y)?;
    d.set_item("z_top", s.z_top)?;
    d.set_item("z_bottom", s.z_bottom)?;
    d.set_item("z_stand", s.z_stand)?;
    d.set_item("foot_lift", s.foot_lift)?;
    d.set_item("pendulum_inertia", s.pendulum_inertia)?;
    d.set_item("joint_margin", ezr_rt::setup::JOINT_MARGIN)?;
    let sim = PyDict::new(py);
    sim.set_item("length", s.similarity.length)?;
    sim.set_item("time", s.similarity.time)?;
    sim.set_item("mass", s.similarity.mass)?;
    sim.set_item("inertia", s.similarity.inertia)?;
    d.set_item("similarity", sim)?;
    let posture = PyDict::new(py);
    for m in &s.margins {
        let j = PyDict::new(py);
        j.set_item("angle", m.angle)?;
        j.set_item("limits", (m.limits.0, m.limits.1))?;
        j.set_item("margin", m.margin)?;
        posture.set_item(&m.name, j)?;
    }
    d.set_item("posture", posture)?;
    let scen = PyDict::new(py);
    for sc in &c.scenarios {
        let e = PyDict::new(py);
        let cfg = &sc.config;
        let gait = PyDict::new(py);
        match sc.scenario {
            ezr_rt::task::Scenario::Run => {
                gait.set_item("strides", cfg.run.strides)?;
                gait.set_item("stride_length", cfg.run.stride_length)?;
                gait.set_item("support_time", cfg.run.support_time)?;
                gait.set_item("flight_time", cfg.run.flight_time)?;
            }
            other => {
                let p = ezr_rt::task::jump_params(other, cfg.dt, &cfg.stance);
                gait.set_item("cycles", p.cycles)?;
                gait.set_item("flight_time", p.flight_time)?;
                gait.set_item("support_time", p.support_time)?;
                gait.set_item("crouch_depth", p.crouch_depth)?;
            }
        }
        gait.set_item("z_stand", cfg.stance.z_stand)?;
        gait.set_item("servo_kp", cfg.servo.kp)?;
        gait.set_item("servo_kd", cfg.servo.kd)?;
        e.set_item("gait", gait)?;
        match &sc.result {
            Ok(ranges) => {
                e.set_item("feasible", true)?;
                e.set_item("reason", py.None())?;
                let r = PyDict::new(py);
                for j in ranges {
                    r.set_item(&j.name, (j.min, j.max))?;
                }
                e.set_item("ranges", r)?;
            }
            Err(why) => {
                e.set_item("feasible", false)?;
                e.set_item("reason", why.to_string())?;
                let joint = match why {
                    ezr_rt::task::TaskError::Infeasible(r) => Some(r.name.clone()),
                    ezr_rt::task::TaskError::FootBelowGround { limited_by, .. } => {
                        limited_by.clone()
                    }
                    _ => None,
                };
                e.set_item("joint", joint)?;
            }
        }
        scen.set_item(format!("{:?}", sc.scenario).to_lowercase(), e)?;
    }
    d.set_item("scenarios", scen)?;
    Ok(d.unbind())
}

/// Whole-body mass (kg), CoM (m) and composite inertia about the CoM (kg·m², world
/// axes) of a robot at joint angles `q` (a dict joint name → rad; joints not given at 0),
/// the base link at the world origin with the world's axes: for comparing the model with
/// another library's (e.g. Pinocchio's).
#[pyfunction]
#[pyo3(signature = (robot, q))]
fn robot_inertia(
    py: Python<'_>,
    robot: Option<std::path::PathBuf>,
    q: std::collections::HashMap<String, f64>,
) -> PyResult<(f64, Vec<f64>, Vec<Vec<f64>>)> {
    let dirs = package_dirs(py);
    let model = load_robot(robot.as_deref(), &dirs).map_err(err)?;
    let names = model.joint_names();
    let mut qv = vec![0.0; model.nq];
    for (name, v) in &q {
        let Some(i) = names.iter().position(|n| n == name) else {
            return Err(err(format_args!(
                "q[{name:?}]: no such revolute joint in the model"
            )));
        };
        if !v.is_finite() {
            return Err(err(format_args!("q[{name:?}] = {v}: must be finite")));
        }
        qv[i] = *v;
    }
    let mut data = ezr_rt::kinematics::KinematicsData::new(&model);
    // The base link at the origin: undo the body frame's turn.
    let base = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::identity(),
        model.base_frame.inverse(),
    );
    ezr_rt::kinematics::forward(&model, &mut data, &base, &qv);
    let c = ezr_rt::kinematics::com(&model, &data);
    let i = ezr_rt::kinematics::centroidal_inertia(&model, &data);
    Ok((
        model.mass,
        vec![c.x, c.y, c.z],
        (0..3)
            .map(|r| (0..3).map(|k| i[(r, k)]).collect())
            .collect(),
    ))
}

/// The default sole `(x_min, x_max, y_min, y_max)`, m.
#[pyfunction]
fn default_sole() -> (f64, f64, f64, f64) {
    (
        DEFAULT_SOLE.x_min,
        DEFAULT_SOLE.x_max,
        DEFAULT_SOLE.y_min,
        DEFAULT_SOLE.y_max,
    )
}

#[pymodule]
fn _ezr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRigidBody>()?;
    m.add_class::<Trajectory>()?;
    m.add("EzrError", m.py().get_type::<EzrError>())?;
    m.add_function(wrap_pyfunction!(support_phase, m)?)?;
    m.add_function(wrap_pyfunction!(plan_jump, m)?)?;
    m.add_function(wrap_pyfunction!(plan_hop, m)?)?;
    m.add_function(wrap_pyfunction!(plan_run, m)?)?;
    m.add_function(wrap_pyfunction!(plan_commands, m)?)?;
    m.add_function(wrap_pyfunction!(default_sole, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(check_robot, m)?)?;
    m.add_function(wrap_pyfunction!(robot_inertia, m)?)?;
    m.add("MAX_ZENITH", ezr_core::support::MAX_ZENITH)?;
    // The caps of every plan and simulation (ezr_core::plan, ezr_core::gait).
    m.add("MIN_DT", MIN_DT)?;
    m.add("MAX_DT", MAX_DT)?;
    m.add("MAX_DURATION", MAX_DURATION)?;
    m.add("MAX_SAMPLES", MAX_SAMPLES)?;
    m.add("MAX_STRIDES", MAX_STRIDES)?;
    m.add("MAX_CYCLES", MAX_CYCLES)?;
    m.add("MAX_COMMANDS", MAX_COMMANDS)?;
    Ok(())
}
