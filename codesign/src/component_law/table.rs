//! [`TableLaw`]: a measured force curve `F(q)` or surface `F(q, qd)`, interpolated by monotone
//! cubics (Fritsch-Carlson), times a tunable scale.

use std::fmt;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use solvers::interp::{Extrapolation, InterpError, Pchip, Pchip2};

/// What a table law does outside its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TableExtrapolation {
    /// No force outside the table: the force is NaN there, so the trial fails (the default: a
    /// measured curve says nothing beyond its range).
    #[default]
    Error,
    /// Continue each end linearly with its value and slope.
    Linear,
}

impl TableExtrapolation {
    fn solver(self) -> Extrapolation {
        match self {
            TableExtrapolation::Error => Extrapolation::Error,
            TableExtrapolation::Linear => Extrapolation::Linear,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Interp {
    /// `F(q)`.
    Q(Pchip),
    /// `F(q, qd)`.
    QQd(Pchip2),
}

/// Validated table data with its interpolant (shared by every [`TableLaw`] built from it).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceTable {
    interp: Interp,
    extrapolate: TableExtrapolation,
    hash: u64,
}

impl ForceTable {
    /// A curve `force[i]` at strictly increasing `q[i]`.
    pub fn curve(
        q: Vec<f64>,
        force: Vec<f64>,
        extrapolate: TableExtrapolation,
    ) -> Result<ForceTable, InterpError> {
        let p = Pchip::new(q, force)?;
        let hash = content_hash(&[p.x(), p.y()], extrapolate);
        Ok(ForceTable {
            interp: Interp::Q(p),
            extrapolate,
            hash,
        })
    }

    /// A surface on the grid `q x qd`, `force[i * qd.len() + j]` at `(q[i], qd[j])`.
    pub fn surface(
        q: Vec<f64>,
        qd: Vec<f64>,
        force: Vec<f64>,
        extrapolate: TableExtrapolation,
    ) -> Result<ForceTable, InterpError> {
        let p = Pchip2::new(q, qd, force)?;
        let hash = content_hash(&[p.x(), p.y(), p.values()], extrapolate);
        Ok(ForceTable {
            interp: Interp::QQd(p),
            extrapolate,
            hash,
        })
    }

    /// The positions.
    pub fn q(&self) -> &[f64] {
        match &self.interp {
            Interp::Q(p) => p.x(),
            Interp::QQd(p) => p.x(),
        }
    }

    /// The velocities of a rate-dependent table (empty for a curve).
    pub fn qd(&self) -> &[f64] {
        match &self.interp {
            Interp::Q(_) => &[],
            Interp::QQd(p) => p.y(),
        }
    }

    /// The forces (row-major over `q x qd` for a surface).
    pub fn force(&self) -> &[f64] {
        match &self.interp {
            Interp::Q(p) => p.y(),
            Interp::QQd(p) => p.values(),
        }
    }

    /// The extrapolation rule.
    pub fn extrapolate(&self) -> TableExtrapolation {
        self.extrapolate
    }

    /// A 64-bit FNV-1a hash of the contents (bits of every number and the extrapolation rule).
    pub fn content_hash(&self) -> u64 {
        self.hash
    }

    /// `(F, dF/dq, dF/dqd)` of the interpolant, unscaled; `None` outside the table without
    /// extrapolation.
    #[inline]
    pub fn eval(&self, q: f64, qd: f64) -> Option<(f64, f64, f64)> {
        let ext = self.extrapolate.solver();
        match &self.interp {
            Interp::Q(p) => p.eval(q, ext).map(|(v, d)| (v, d, 0.0)),
            Interp::QQd(p) => p.eval(q, qd, ext),
        }
    }

    /// Why the table has no value at `(q, qd)`, if it has none.
    pub fn out_of_range(&self, q: f64, qd: f64) -> Option<String> {
        if self.eval(q, qd).is_some() {
            return None;
        }
        let (lo, hi) = (self.q()[0], self.q()[self.q().len() - 1]);
        if !(q >= lo && q <= hi) {
            return Some(format!("q = {q} is outside the table's range [{lo}, {hi}]"));
        }
        match self.qd() {
            [lo, .., hi] => Some(format!(
                "qd = {qd} is outside the table's range [{lo}, {hi}]"
            )),
            _ => Some(format!("no value at q = {q}, qd = {qd}")),
        }
    }
}

fn content_hash(parts: &[&[f64]], ext: TableExtrapolation) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: u64| {
        for byte in b.to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for p in parts {
        eat(p.len() as u64);
        for v in *p {
            eat(v.to_bits());
        }
    }
    eat(ext as u64);
    h
}

/// A tabulated force law: `F = scale * table(q[, qd])`.
///
/// Serialised canonically with the table's contents: `{"q": [...], "qd": [...] (surfaces only),
/// "force": [...], "extrapolate": "error" | "linear", "scale": s}`.
#[derive(Clone, PartialEq)]
pub struct TableLaw {
    table: Arc<ForceTable>,
    scale: f64,
}

impl TableLaw {
    /// The law `scale * table`.
    pub fn new(table: Arc<ForceTable>, scale: f64) -> TableLaw {
        TableLaw { table, scale }
    }

    /// The table.
    pub fn table(&self) -> &ForceTable {
        &self.table
    }

    /// The force multiplier.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The force; NaN outside the table without extrapolation (0 everywhere when the scale is
    /// 0: no springs, no force).
    #[inline]
    pub fn force(&self, q: f64, qd: f64) -> f64 {
        if self.scale == 0.0 {
            return 0.0;
        }
        match self.table.eval(q, qd) {
            Some((v, _, _)) => self.scale * v,
            None => f64::NAN,
        }
    }

    /// `(F, dF/dq, dF/dqd)` from the interpolant; NaN outside the table without extrapolation.
    pub fn force_and_gradient(&self, q: f64, qd: f64) -> (f64, f64, f64) {
        if self.scale == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        match self.table.eval(q, qd) {
            Some((v, dq, dqd)) => (self.scale * v, self.scale * dq, self.scale * dqd),
            None => (f64::NAN, f64::NAN, f64::NAN),
        }
    }
}

impl fmt::Debug for TableLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TableLaw")
            .field("points", &self.table.q().len())
            .field("qd_points", &self.table.qd().len())
            .field("content_hash", &format_args!("{:016x}", self.table.hash))
            .field("extrapolate", &self.table.extrapolate)
            .field("scale", &self.scale)
            .finish()
    }
}

/// The serde form of a [`TableLaw`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableSpec {
    q: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    qd: Vec<f64>,
    force: Vec<f64>,
    #[serde(default)]
    extrapolate: TableExtrapolation,
    scale: f64,
}

impl Serialize for TableLaw {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        TableSpec {
            q: self.table.q().to_vec(),
            qd: self.table.qd().to_vec(),
            force: self.table.force().to_vec(),
            extrapolate: self.table.extrapolate,
            scale: self.scale,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for TableLaw {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = TableSpec::deserialize(d)?;
        let table = if s.qd.is_empty() {
            ForceTable::curve(s.q, s.force, s.extrapolate)
        } else {
            ForceTable::surface(s.q, s.qd, s.force, s.extrapolate)
        }
        .map_err(serde::de::Error::custom)?;
        if !s.scale.is_finite() {
            return Err(serde::de::Error::custom("table scale must be finite"));
        }
        Ok(TableLaw::new(Arc::new(table), s.scale))
    }
}
