//! Model-space curves as surfaces and trims read them: 126 B-splines and 110 lines exactly
//! (a line as a degree-1 B-spline over `[0, 1]`), and for projection onto a surface also 100
//! arcs and 102 composites of them, each with its own 124 transform.

use glam::{DAffine3, DVec2, DVec3};

use super::model::Model;
use super::nurbs::NurbsCurve;
use super::params::{EntityError, R};

/// A model-space curve that a 118 or 122 is built from: a 126, or a 110 as a degree-1
/// B-spline over `[0, 1]`, with its own 124 transform.
pub fn model_curve(model: &Model, ptr: i64, from: usize) -> R<(NurbsCurve, DAffine3)> {
    let e = model.entry(ptr, from)?;
    let p = model.params(e)?;
    let c = match e.etype {
        126 => NurbsCurve::from_params(&p)?,
        110 => {
            let h = |i: usize| -> R<[f64; 4]> { Ok([p.real(i)?, p.real(i + 1)?, p.real(i + 2)?, 1.0]) };
            NurbsCurve { deg: 1, knots: vec![0.0, 0.0, 1.0, 1.0], pts: vec![h(1)?, h(4)?], rational: false }
        }
        t => {
            let msg = format!("curve D {} is entity type {t}; only 126 and 110 are supported here", e.de);
            return Err(EntityError::new(e.line, msg));
        }
    };
    Ok((c, model.transform(e)?))
}

/// One model-space curve piece: its point at a parameter, over a span.
pub struct ModelPiece {
    pub eval: Box<dyn Fn(f64) -> DVec3>,
    pub span: [f64; 2],
}

/// The model-space curve `ptr` as pieces in order (a 102 flattened), each with its 124.
pub fn model_curve_pieces(model: &Model, ptr: i64, line: usize, depth: usize, out: &mut Vec<ModelPiece>) -> R<()> {
    if depth > 16 {
        return Err(EntityError::new(line, "composite curves nested deeper than 16 (cyclic?)"));
    }
    let e = model.entry(ptr, line)?;
    let p = model.params(e)?;
    let xf = model.transform(e)?;
    match e.etype {
        110 | 126 => {
            let (c, xf) = model_curve(model, ptr, line)?;
            let span = c.domain();
            out.push(ModelPiece { eval: Box::new(move |x| xf.transform_point3(c.eval3(x))), span });
        }
        100 => {
            let z = p.real(1)?;
            let c = DVec2::new(p.real(2)?, p.real(3)?);
            let (a, b) = (DVec2::new(p.real(4)?, p.real(5)?) - c, DVec2::new(p.real(6)?, p.real(7)?) - c);
            let (r, a0) = (a.length(), a.to_angle());
            let mut a1 = b.to_angle();
            while a1 <= a0 + 1e-12 {
                a1 += std::f64::consts::TAU;
            }
            let f = move |t: f64| xf.transform_point3((c + DVec2::from_angle(t) * r).extend(z));
            out.push(ModelPiece { eval: Box::new(f), span: [a0, a1] });
        }
        102 => {
            for k in 0..p.count(1, 1 << 20)? {
                model_curve_pieces(model, p.int(2 + k)?, p.line(2 + k), depth + 1, out)?;
            }
        }
        t => {
            let msg = format!("model-space curve D {} is entity type {t}, which cannot be projected yet", e.de);
            return Err(EntityError::new(e.line, msg));
        }
    }
    Ok(())
}

/// Points along a model-space curve (33 per piece), for the extent of a plane.
pub fn model_curve_points(model: &Model, ptr: i64, line: usize) -> R<Vec<DVec3>> {
    let mut pieces = Vec::new();
    model_curve_pieces(model, ptr, line, 0, &mut pieces)?;
    Ok(pieces
        .iter()
        .flat_map(|p| (0..=32).map(move |k| (p.eval)(p.span[0] + (p.span[1] - p.span[0]) * k as f64 / 32.0)))
        .collect())
}
