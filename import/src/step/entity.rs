//! Typed access to the instances of an exchange structure: an instance by its `#N` (a
//! dangling reference is an error naming the line that made it), its record of a given type
//! (also inside a complex instance), and its arguments by position, each checked for its kind
//! and presence so that a wrong argument count or type is an error naming the instance and
//! its line, never a panic.

use glam::{DVec2, DVec3};

use super::part21::{Exchange, Instance, Record, Value};
use crate::iges::params::{EntityError, R};

/// One record of one instance.
#[derive(Clone, Copy)]
pub struct Ent<'a> {
    pub inst: &'a Instance,
    pub rec: &'a Record,
}

impl<'a> Ent<'a> {
    pub fn id(&self) -> u64 {
        self.inst.id
    }

    pub fn line(&self) -> usize {
        self.inst.line
    }

    pub fn err(&self, msg: impl std::fmt::Display) -> EntityError {
        EntityError::new(self.inst.line, format!("#{} {}: {msg}", self.inst.id, self.rec.name))
    }

    pub fn arg(&self, k: usize) -> R<&'a Value> {
        self.rec
            .args
            .get(k)
            .ok_or_else(|| self.err(format!("has {} arguments; argument {} is missing", self.rec.args.len(), k + 1)))
    }

    fn wrong<T>(&self, k: usize, want: &str, v: &Value) -> R<T> {
        Err(self.err(format!("argument {} should be {want}, not {}", k + 1, v.kind())))
    }

    pub fn real(&self, k: usize) -> R<f64> {
        let v = self.arg(k)?;
        real_of(v).map_or_else(|| self.wrong(k, "a number", v), Ok)
    }

    pub fn int(&self, k: usize) -> R<i64> {
        match self.arg(k)? {
            Value::Int(i) => Ok(*i),
            v => self.wrong(k, "an integer", v),
        }
    }

    pub fn reference(&self, k: usize) -> R<u64> {
        match self.arg(k)? {
            Value::Ref(i) => Ok(*i),
            v => self.wrong(k, "a reference #N", v),
        }
    }

    pub fn list(&self, k: usize) -> R<&'a [Value]> {
        match self.arg(k)? {
            Value::List(v) => Ok(v),
            v => self.wrong(k, "a list", v),
        }
    }

    /// A list of references.
    pub fn refs(&self, k: usize) -> R<Vec<u64>> {
        self.list(k)?
            .iter()
            .map(|v| match v {
                Value::Ref(i) => Ok(*i),
                v => self.wrong(k, "a list of references", v),
            })
            .collect()
    }

    pub fn reals(&self, k: usize) -> R<Vec<f64>> {
        self.list(k)?.iter().map(|v| real_of(v).map_or_else(|| self.wrong(k, "a list of numbers", v), Ok)).collect()
    }

    pub fn ints(&self, k: usize) -> R<Vec<i64>> {
        self.list(k)?
            .iter()
            .map(|v| match v {
                Value::Int(i) => Ok(*i),
                v => self.wrong(k, "a list of integers", v),
            })
            .collect()
    }

    /// `.T.` or `.F.` (`.U.` counts as true).
    pub fn boolean(&self, k: usize) -> R<bool> {
        match self.arg(k)? {
            Value::Enum(e) if e == "T" || e == "U" => Ok(true),
            Value::Enum(e) if e == "F" => Ok(false),
            v => self.wrong(k, "a boolean .T. or .F.", v),
        }
    }

    pub fn enumeration(&self, k: usize) -> R<&'a str> {
        match self.arg(k)? {
            Value::Enum(e) => Ok(e),
            v => self.wrong(k, "an enumeration", v),
        }
    }

    /// A string argument, or "" where it is `$` or not a string.
    pub fn text(&self, k: usize) -> &'a str {
        match self.rec.args.get(k) {
            Some(Value::Str(s)) => s,
            _ => "",
        }
    }
}

/// A number, also inside a typed value (`LENGTH_MEASURE(1.)`).
pub fn real_of(v: &Value) -> Option<f64> {
    match v {
        Value::Real(x) => Some(*x),
        Value::Int(i) => Some(*i as f64),
        Value::Typed(_, a) if a.len() == 1 => real_of(&a[0]),
        _ => None,
    }
}

/// The exchange structure with checked look-ups.
pub struct Model<'a> {
    pub x: &'a Exchange,
    /// Radians per unit of the file's plane angles (1, or pi / 180 for degrees).
    pub angle: f64,
}

impl<'a> Model<'a> {
    pub fn inst(&self, id: u64, from: usize) -> R<&'a Instance> {
        self.x
            .get(id)
            .ok_or_else(|| EntityError::new(from, format!("#{id} is referred to but not defined in the file")))
    }

    /// Instance `id` as a `name`, or why not.
    pub fn ent(&self, id: u64, from: usize, name: &str) -> R<Ent<'a>> {
        let inst = self.inst(id, from)?;
        match inst.part(name) {
            Some(rec) => Ok(Ent { inst, rec }),
            None => {
                Err(EntityError::new(inst.line, format!("#{id} is {}, where {name} is expected", inst.type_name())))
            }
        }
    }

    /// The first record of instance `id` (its only one when simple).
    pub fn any(&self, id: u64, from: usize) -> R<Ent<'a>> {
        let inst = self.inst(id, from)?;
        let rec = inst.records.first().ok_or_else(|| EntityError::new(inst.line, format!("#{id} has no record")))?;
        Ok(Ent { inst, rec })
    }

    pub fn point(&self, id: u64, from: usize) -> R<DVec3> {
        let e = self.ent(id, from, "CARTESIAN_POINT")?;
        let c = e.reals(1)?;
        if c.is_empty() || c.len() > 3 || c.iter().any(|v| !v.is_finite() || v.abs() > 1e15) {
            return Err(e.err(format!("{} coordinates, or one beyond 1e15", c.len())));
        }
        Ok(DVec3::new(c[0], c.get(1).copied().unwrap_or(0.0), c.get(2).copied().unwrap_or(0.0)))
    }

    pub fn point2(&self, id: u64, from: usize) -> R<DVec2> {
        Ok(self.point(id, from)?.truncate())
    }

    /// A DIRECTION, normalized.
    pub fn direction(&self, id: u64, from: usize) -> R<DVec3> {
        let e = self.ent(id, from, "DIRECTION")?;
        let c = e.reals(1)?;
        let d = DVec3::new(
            c.first().copied().unwrap_or(0.0),
            c.get(1).copied().unwrap_or(0.0),
            c.get(2).copied().unwrap_or(0.0),
        );
        let n = d.length();
        if c.is_empty() || c.len() > 3 || !n.is_normal() || !n.is_finite() {
            return Err(e.err("a zero or non-finite direction"));
        }
        Ok(d / n)
    }

    /// AXIS1_PLACEMENT: a point and a unit direction (z where absent).
    pub fn axis1(&self, id: u64, from: usize) -> R<(DVec3, DVec3)> {
        let ax = self.ent(id, from, "AXIS1_PLACEMENT")?;
        let p = self.point(ax.reference(1)?, ax.line())?;
        let d = match ax.arg(2)? {
            Value::Ref(r) => self.direction(*r, ax.line())?,
            _ => DVec3::Z,
        };
        Ok((p, d))
    }

    /// AXIS2_PLACEMENT_3D (or _2D): origin and the right-handed axes `x, y, z`.
    pub fn frame(&self, id: u64, from: usize) -> R<Frame> {
        let inst = self.inst(id, from)?;
        if let Some(rec) = inst.part("AXIS2_PLACEMENT_2D") {
            let e = Ent { inst, rec };
            let o = self.point(e.reference(1)?, e.line())?;
            let x = match e.arg(2)? {
                Value::Ref(r) => self.direction(*r, e.line())?,
                _ => DVec3::X,
            };
            let x = DVec3::new(x.x, x.y, 0.0).normalize_or(DVec3::X);
            return Ok(Frame { o, x, y: DVec3::Z.cross(x), z: DVec3::Z });
        }
        let e = self.ent(id, from, "AXIS2_PLACEMENT_3D")?;
        let o = self.point(e.reference(1)?, e.line())?;
        let z = match e.arg(2)? {
            Value::Ref(r) => self.direction(*r, e.line())?,
            _ => DVec3::Z,
        };
        let xr = match e.arg(3)? {
            Value::Ref(r) => self.direction(*r, e.line())?,
            _ => {
                if z.x.abs() < 0.9 {
                    DVec3::X
                } else {
                    DVec3::Y
                }
            }
        };
        let x = (xr - z * z.dot(xr)).normalize_or_zero();
        if x == DVec3::ZERO {
            return Err(e.err("its reference direction is parallel to its axis"));
        }
        Ok(Frame { o, x, y: z.cross(x), z })
    }
}

/// A placement: origin and orthonormal right-handed axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub o: DVec3,
    pub x: DVec3,
    pub y: DVec3,
    pub z: DVec3,
}

impl Frame {
    pub fn affine(&self) -> glam::DAffine3 {
        glam::DAffine3::from_cols(self.x, self.y, self.z, self.o)
    }

    /// Local coordinates of a model point.
    pub fn local(&self, p: DVec3) -> DVec3 {
        let d = p - self.o;
        DVec3::new(d.dot(self.x), d.dot(self.y), d.dot(self.z))
    }
}
