//! Real-file cleanup of trim loops before classification: non-finite and zero-length
//! segments are dropped, loops are closed exactly (tiny gaps snapped, larger ones bridged by
//! a line), and empty loops removed. Each repair is reported as a warning, never a panic.

use glam::DVec2;

use crate::trim::{TrimLoop, TrimSegment, TrimSurface};

/// Gaps up to this fraction of the trim's size are closed silently; larger ones with a
/// warning.
pub const SILENT_GAP: f64 = 1e-9;

/// The repaired loops and one warning per loop that needed more than rounding-level fixes.
pub fn repair(surface: &TrimSurface) -> (TrimSurface, Vec<String>) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for s in surface.loops.iter().flat_map(|l| &l.segments) {
        for p in s.points().iter().filter(|p| p.is_finite()) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let scale = if lo.x <= hi.x { (hi - lo).length().max(f64::MIN_POSITIVE) } else { 1.0 };
    let snap = 1e-13 * scale;
    let silent = SILENT_GAP * scale;
    let mut warnings = Vec::new();
    let mut loops = Vec::with_capacity(surface.loops.len());
    for (li, l) in surface.loops.iter().enumerate() {
        let mut non_finite = 0;
        let mut zero = 0;
        let mut segs: Vec<TrimSegment> = Vec::with_capacity(l.segments.len() + 1);
        for s in &l.segments {
            if !s.is_finite() || !(1..=crate::trim::MAX_DEGREE).contains(&s.degree()) {
                non_finite += 1;
                continue;
            }
            let p = s.points();
            if p.iter().all(|q| (*q - p[0]).length() <= snap) {
                zero += 1;
                continue;
            }
            segs.push(s.clone());
        }
        let (mut gaps, mut largest) = (0usize, 0.0f64);
        let mut closed: Vec<TrimSegment> = Vec::with_capacity(segs.len() + 2);
        for seg in &segs {
            let mut s = seg.clone();
            if let Some(prev) = closed.last() {
                let e = prev.end();
                let g = (s.start() - e).length();
                if g > 0.0 && g <= snap {
                    s.p[0] = e;
                } else if g > snap {
                    closed.push(TrimSegment::line(e, s.start()));
                    if g > silent {
                        gaps += 1;
                        largest = largest.max(g);
                    }
                }
            }
            closed.push(s);
        }
        // Close the loop back to its first segment.
        if let (Some(first), Some(last)) = (closed.first().map(|s| s.start()), closed.last().map(|s| s.end())) {
            let g = (first - last).length();
            if g > 0.0 && g <= snap {
                let k = closed.len() - 1;
                if let Some(e) = closed[k].p.last_mut() {
                    *e = first;
                }
            } else if g > snap {
                closed.push(TrimSegment::line(last, first));
                if g > silent {
                    gaps += 1;
                    largest = largest.max(g);
                }
            }
        }
        let mut notes = Vec::new();
        if non_finite > 0 {
            notes.push(format!("dropped {non_finite} segment(s) with NaN, infinite points or a bad degree"));
        }
        if zero > 0 {
            notes.push(format!("dropped {zero} zero-length segment(s)"));
        }
        if gaps > 0 {
            notes.push(format!("closed {gaps} gap(s) with lines (largest {largest:.3e})"));
        }
        let extent = closed
            .iter()
            .flat_map(|s| s.points().to_vec())
            .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(a, b), p| (a.min(p), b.max(p)));
        let flat = closed.is_empty() || (extent.1 - extent.0).min_element() <= snap;
        if flat {
            notes.push("dropped: it encloses no area".into());
        }
        if !notes.is_empty() {
            warnings.push(format!("trim loop {li}: {}", notes.join("; ")));
        }
        if !flat {
            loops.push(TrimLoop { segments: closed });
        }
    }
    (TrimSurface { loops }, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn gaps_are_closed_and_degenerates_dropped() {
        let l = TrimLoop {
            segments: vec![
                TrimSegment::line(v(0.0, 0.0), v(1.0, 0.0)),
                TrimSegment::line(v(1.0, 0.0), v(1.0, 0.0)),  // zero length
                TrimSegment::line(v(1.0, 1e-3), v(1.0, 1.0)), // gap 1e-3
                TrimSegment::line(v(1.0, 1.0), v(f64::NAN, 1.0)),
                TrimSegment::line(v(0.0, 1.0), v(0.0, 1e-16)), // rounding gap, snapped at close
            ],
        };
        let (r, w) = repair(&TrimSurface { loops: vec![l, TrimLoop::default()] });
        assert_eq!(r.loops.len(), 1);
        let segs = &r.loops[0].segments;
        for k in 0..segs.len() {
            assert_eq!(segs[k].end(), segs[(k + 1) % segs.len()].start(), "segment {k} of {segs:?}");
        }
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("zero-length") && w[0].contains("NaN") && w[0].contains("gap"), "{w:?}");
        assert!(w[1].contains("no area"));
    }
}
