//! The B-rep entities some writers use instead of 144 (IGES 5.3, 4.149-4.152): a 186
//! manifold solid's shells (514), their faces (510) on a surface with loops (508) of edges
//! (504 edge lists over 502 vertex lists). A face becomes a trimmed surface: each loop from
//! its edges' parameter-space curves where the loop gives them, else from the edges'
//! model-space curves projected onto the surface, in the loop's edge order and orientation.

use glam::{DAffine3, DVec2};
use renderer::trim::TrimLoop;

use super::curve::model_curve_pieces;
use super::model::{Entry, Model};
use super::params::{EntityError, R};
use super::project::project_pieces;
use super::surface::Surface;
use super::trim::{Trims, param_curve};

/// The 510 faces of a 186 (through its shells) or of a 514, with nothing else.
pub fn faces<'a>(model: &'a Model, e: &'a Entry) -> R<Vec<&'a Entry>> {
    let p = model.params(e)?;
    let shells: Vec<&Entry> = match e.etype {
        186 => {
            // SHELL, SOF, N voids, then (VOID, VOF) pairs.
            let mut v = vec![model.entry(p.int(1)?, p.line(1))?];
            for k in 0..p.count(3, 1 << 16)? {
                v.push(model.entry(p.int(4 + 2 * k)?, p.line(4 + 2 * k))?);
            }
            v
        }
        _ => vec![e],
    };
    let mut out = Vec::new();
    for s in shells {
        if s.etype != 514 {
            return Err(EntityError::new(s.line, format!("shell D {} is entity type {}, not 514", s.de, s.etype)));
        }
        let q = model.params(s)?;
        for k in 0..q.count(1, 1 << 20)? {
            let f = model.entry(q.int(2 + 2 * k)?, q.line(2 + 2 * k))?;
            if f.etype != 510 {
                return Err(EntityError::new(f.line, format!("face D {} is entity type {}, not 510", f.de, f.etype)));
            }
            out.push(f);
        }
    }
    Ok(out)
}

/// A 510 face's loops in its surface's `(s, t)` domain; `to_surface` maps model space to the
/// surface's definition space (for projected edges).
pub fn face_loops(model: &Model, face: &Entry, surface: &Surface, to_surface: DAffine3, tol: f64) -> R<Trims> {
    let p = model.params(face)?;
    let n = p.count(2, 1 << 20)?;
    let mut t = Trims::default();
    for k in 0..n {
        let ptr = p.int(4 + k)?;
        match face_loop(model, ptr, p.line(4 + k), surface, to_surface, tol, &mut t) {
            Ok(l) => t.loops.push(l),
            Err(err) => t.warnings.push((err.line, format!("{}; loop {k} left out", err.text()))),
        }
    }
    if t.loops.is_empty() {
        let d = surface.domain();
        t.loops.push(TrimLoop::rect(DVec2::new(d[0][0], d[1][0]), DVec2::new(d[0][1], d[1][1])));
        t.domain_outer = true;
    }
    Ok(t)
}

/// One 508 loop: per edge TYPE, EDGE, NDX, OF, K, then K (ISOP, CURV) pairs.
fn face_loop(
    model: &Model,
    ptr: i64,
    line: usize,
    surface: &Surface,
    to_surface: DAffine3,
    tol: f64,
    curves: &mut Trims,
) -> R<TrimLoop> {
    let e = model.entry(ptr, line)?;
    if e.etype != 508 {
        return Err(EntityError::new(e.line, format!("loop D {} is entity type {}, not 508", e.de, e.etype)));
    }
    let p = model.params(e)?;
    let n = p.count(1, 1 << 20)?;
    let mut segments = Vec::new();
    let mut at = 2;
    for _ in 0..n {
        let kind = p.int(at)?;
        let (list, index, forward) = (p.int(at + 1)?, p.count(at + 2, 1 << 24)?, p.int(at + 3)? == 1);
        let k = p.count(at + 4, 1 << 10)?;
        let mut edge = Vec::new();
        if k > 0 && p.int(at + 6)? != 0 {
            // The parameter-space curve runs along the loop already.
            param_curve(model, p.int(at + 6)?, p.line(at + 6), tol, 0, &mut edge, curves)?;
        } else if kind == 0 {
            let el = model.entry(list, p.line(at + 1))?;
            if el.etype != 504 {
                return Err(EntityError::new(
                    el.line,
                    format!("edge list D {} is entity type {}, not 504", el.de, el.etype),
                ));
            }
            let q = model.params(el)?;
            let ne = q.count(1, 1 << 24)?;
            if index == 0 || index > ne {
                return Err(EntityError::about(508, e.de, p.line(at + 2), format!("edge {index} of {ne}")));
            }
            let cptr = q.int(2 + 5 * (index - 1))?;
            let mut pieces = Vec::new();
            model_curve_pieces(model, cptr, q.line(2 + 5 * (index - 1)), 0, &mut pieces)?;
            let (segs, dist) = project_pieces(surface, to_surface, &pieces, tol);
            curves.curves += 1;
            curves.projected += 1;
            curves.max_projection_distance = curves.max_projection_distance.max(dist);
            edge = if forward { segs } else { TrimLoop { segments: segs }.reversed().segments };
        }
        segments.extend(edge);
        at += 5 + 2 * k;
    }
    if segments.is_empty() {
        return Err(EntityError::about(508, e.de, e.line, "no edge curves"));
    }
    Ok(TrimLoop { segments })
}
