//! ZMP references: the support polygon of a flat rectangular foot and piecewise-linear
//! ZMP knots that must lie inside it.

use core::fmt;

/// The support polygon of a flat rectangular sole, in the support frame (origin at the
/// sole centre), m: `x_min ≤ X ≤ x_max`, `y_min ≤ Y ≤ y_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportPolygon {
    /// Rear edge, m.
    pub x_min: f64,
    /// Front edge, m.
    pub x_max: f64,
    /// Right edge, m.
    pub y_min: f64,
    /// Left edge, m.
    pub y_max: f64,
}

/// Why a support polygon or ZMP reference was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ZmpReferenceError {
    /// A value is NaN or infinite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
        /// Knot index, if the field belongs to a knot.
        knot: Option<usize>,
    },
    /// The polygon is empty: need `x_min < x_max` and `y_min < y_max` (m).
    EmptyPolygon,
    /// A knot lies outside the support polygon.
    OutsidePolygon {
        /// Knot index.
        knot: usize,
        /// The knot's ZMP, m (support frame).
        zmp: [f64; 2],
        /// The polygon.
        polygon: SupportPolygon,
    },
    /// Knot times must start at 0 s and increase strictly.
    TimesNotIncreasing {
        /// Knot index.
        knot: usize,
        /// Its time, s.
        t: f64,
    },
    /// There are more knots than the capacity `N`; the first rejected knot is handed back.
    Full {
        /// The rejected knot `(t, x, y)`.
        rejected: [f64; 3],
    },
    /// At least one knot is needed.
    Empty,
}

impl fmt::Display for ZmpReferenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ZmpReferenceError::NonFinite {
                field,
                knot: Some(k),
            } => write!(f, "zmp knot {k}: {field} must be finite"),
            ZmpReferenceError::NonFinite { field, knot: None } => {
                write!(f, "{field} must be finite")
            }
            ZmpReferenceError::EmptyPolygon => write!(
                f,
                "support polygon is empty: need x_min < x_max and y_min < y_max"
            ),
            ZmpReferenceError::OutsidePolygon {
                knot,
                zmp,
                polygon: p,
            } => write!(
                f,
                "zmp knot {knot} at ({}, {}) m is outside the support polygon x in [{}, {}] m, y in [{}, {}] m",
                zmp[0], zmp[1], p.x_min, p.x_max, p.y_min, p.y_max
            ),
            ZmpReferenceError::TimesNotIncreasing { knot, t } => {
                write!(
                    f,
                    "zmp knot {knot}: t = {t} s; knot times must start at 0 s and increase strictly"
                )
            }
            ZmpReferenceError::Full { rejected } => {
                write!(
                    f,
                    "too many zmp knots: no room for knot at t = {} s",
                    rejected[0]
                )
            }
            ZmpReferenceError::Empty => write!(f, "zmp reference needs at least one knot"),
        }
    }
}
impl core::error::Error for ZmpReferenceError {}

impl SupportPolygon {
    /// A validated rectangle.
    pub fn new(x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Result<Self, ZmpReferenceError> {
        for (v, n) in [
            (x_min, "polygon.x_min"),
            (x_max, "polygon.x_max"),
            (y_min, "polygon.y_min"),
            (y_max, "polygon.y_max"),
        ] {
            if !v.is_finite() {
                return Err(ZmpReferenceError::NonFinite {
                    field: n,
                    knot: None,
                });
            }
        }
        if !(x_min < x_max && y_min < y_max) {
            return Err(ZmpReferenceError::EmptyPolygon);
        }
        Ok(SupportPolygon {
            x_min,
            x_max,
            y_min,
            y_max,
        })
    }

    /// A sole of `length` (along x) by `width` (along y), m, centred on the support point.
    pub fn centered(length: f64, width: f64) -> Result<Self, ZmpReferenceError> {
        Self::new(-0.5 * length, 0.5 * length, -0.5 * width, 0.5 * width)
    }

    /// `true` if `p` (m, support frame) is inside or on the boundary.
    #[inline]
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.x_min && p[0] <= self.x_max && p[1] >= self.y_min && p[1] <= self.y_max
    }

    /// The nearest point of the polygon to `p` (m).
    #[inline]
    pub fn clamp(&self, p: [f64; 2]) -> [f64; 2] {
        [
            p[0].clamp(self.x_min, self.x_max),
            p[1].clamp(self.y_min, self.y_max),
        ]
    }

    /// The ZMP box of a double support, relative to `origin` (world x-y, m): the left sole
    /// centred at `left`, the right at `right` (world x-y, m), each with the polygon
    /// `sole` of the left foot (the right foot's is its [`mirrored`](Self::mirrored) copy).
    /// Its x range is where both soles overlap in x; its y range runs from the right
    /// sole's right edge to the left sole's left edge. Each of its corners lies in one
    /// sole, so the box lies in the soles' convex hull (it is the hull for soles side by
    /// side). [`ZmpReferenceError::EmptyPolygon`] when the soles do not overlap in x or the
    /// left one is not to the left of the right one.
    pub fn double_support(
        left: [f64; 2],
        right: [f64; 2],
        sole: &SupportPolygon,
        origin: [f64; 2],
    ) -> Result<Self, ZmpReferenceError> {
        let r = sole.mirrored();
        let x_min = (left[0] + sole.x_min).max(right[0] + r.x_min);
        let x_max = (left[0] + sole.x_max).min(right[0] + r.x_max);
        // The left sole must not reach further right, nor less far left, than the right
        // one: otherwise the feet are crossed and the box would not join them.
        if !(left[1] + sole.y_min >= right[1] + r.y_min
            && left[1] + sole.y_max >= right[1] + r.y_max)
        {
            return Err(ZmpReferenceError::EmptyPolygon);
        }
        Self::new(
            x_min - origin[0],
            x_max - origin[0],
            right[1] + r.y_min - origin[1],
            left[1] + sole.y_max - origin[1],
        )
    }

    /// Mirror across the x axis (y → −y): the polygon of the other foot.
    pub fn mirrored(&self) -> Self {
        SupportPolygon {
            x_min: self.x_min,
            x_max: self.x_max,
            y_min: -self.y_max,
            y_max: -self.y_min,
        }
    }
}

/// A ZMP reference in the support frame: up to `N` knots `(t, X, Y)` (s, m, m), t
/// starting at 0 and strictly increasing, interpolated linearly and held after the last
/// knot. Because the polygon is convex, knots inside it keep the whole reference inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpReference<const N: usize> {
    knots: [[f64; 3]; N],
    len: usize,
}

impl<const N: usize> ZmpReference<N> {
    /// Validated reference from knots `(t, X, Y)`.
    pub fn new(knots: &[[f64; 3]], polygon: &SupportPolygon) -> Result<Self, ZmpReferenceError> {
        if knots.is_empty() {
            return Err(ZmpReferenceError::Empty);
        }
        if knots.len() > N {
            return Err(ZmpReferenceError::Full { rejected: knots[N] });
        }
        let mut r = ZmpReference {
            knots: [[0.0; 3]; N],
            len: 0,
        };
        for (k, kn) in knots.iter().enumerate() {
            for (v, n) in kn.iter().zip(["t", "x", "y"]) {
                if !v.is_finite() {
                    return Err(ZmpReferenceError::NonFinite {
                        field: n,
                        knot: Some(k),
                    });
                }
            }
            let ok_t = if k == 0 {
                kn[0] == 0.0
            } else {
                kn[0] > knots[k - 1][0]
            };
            if !ok_t {
                return Err(ZmpReferenceError::TimesNotIncreasing { knot: k, t: kn[0] });
            }
            if !polygon.contains([kn[1], kn[2]]) {
                return Err(ZmpReferenceError::OutsidePolygon {
                    knot: k,
                    zmp: [kn[1], kn[2]],
                    polygon: *polygon,
                });
            }
            r.knots[k] = *kn;
        }
        r.len = knots.len();
        Ok(r)
    }

    /// A constant ZMP `(x, y)` (m).
    pub fn constant(x: f64, y: f64, polygon: &SupportPolygon) -> Result<Self, ZmpReferenceError> {
        Self::new(&[[0.0, x, y]], polygon)
    }

    /// The knots.
    pub fn knots(&self) -> &[[f64; 3]] {
        &self.knots[..self.len]
    }

    /// The reference ZMP at local time `t` (s), m.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 2] {
        let k = &self.knots[..self.len];
        // Knot counts are small and fixed: a linear scan is O(N) with N a constant.
        let mut i = 0;
        while i + 1 < k.len() && t >= k[i + 1][0] {
            i += 1;
        }
        if i + 1 == k.len() || t <= k[i][0] {
            return [k[i][1], k[i][2]];
        }
        let w = (t - k[i][0]) / (k[i + 1][0] - k[i][0]);
        [
            k[i][1] + w * (k[i + 1][1] - k[i][1]),
            k[i][2] + w * (k[i + 1][2] - k[i][2]),
        ]
    }
}

#[cfg(test)]
mod tests;
