//! Geometry in data coordinates: the plotting rectangle ([`Rect`]), polylines clipped to it
//! (Liang–Barsky, [`clip_polylines`]) so that a fixed range narrower than the data is fine,
//! and thinning of long traces to a few points per pixel column ([`decimate`]).

use super::axes::Axis;

/// An axis-aligned rectangle in data coordinates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    pub fn of(x: &Axis, y: &Axis) -> Self {
        Self::new((x.lo, x.hi), (y.lo, y.hi))
    }

    pub fn new(x: (f64, f64), y: (f64, f64)) -> Self {
        Self {
            x0: x.0,
            x1: x.1,
            y0: y.0,
            y1: y.1,
        }
    }

    pub fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Clips the segment `a–b` to `r` (Liang–Barsky); `None` if it misses.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Splits a sequence of points (`None` = a gap) into polylines clipped to `r`.
pub(super) fn clip_polylines(
    points: impl IntoIterator<Item = Option<(f64, f64)>>,
    r: &Rect,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    for p in points {
        let Some(q) = p else {
            flush(&mut cur, &mut out);
            prev = None;
            continue;
        };
        match prev {
            None => {
                if r.contains(q) {
                    cur.push(q);
                }
            }
            Some(p0) => match clip_segment(p0, q, r) {
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        flush(&mut cur, &mut out);
                        cur.push(a);
                    }
                    cur.push(b);
                    if b != q {
                        flush(&mut cur, &mut out);
                    }
                }
                None => flush(&mut cur, &mut out),
            },
        }
        prev = Some(q);
    }
    flush(&mut cur, &mut out);
    out
}

/// Thins a polyline with many points to at most about `4 × buckets` points, keeping the first,
/// minimum, maximum and last point of each x bucket (in their order). A polyline whose x does
/// not ascend (a loop, a curve turning back) is returned unchanged.
pub(super) fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 4 * buckets.max(1) || points.windows(2).any(|w| w[1].0 < w[0].0) {
        return points.to_vec();
    }
    let (x0, x1) = (points[0].0, points[points.len() - 1].0);
    let width = (x1 - x0) / buckets as f64;
    if !(width.is_finite() && width > 0.0) {
        return points.to_vec();
    }
    let bucket_of = |x: f64| (((x - x0) / width).floor().max(0.0) as usize).min(buckets - 1);
    let mut out = Vec::with_capacity(4 * buckets);
    let mut start = 0;
    while start < points.len() {
        let b = bucket_of(points[start].0);
        let mut end = start + 1;
        while end < points.len() && bucket_of(points[end].0) == b {
            end += 1;
        }
        let chunk = &points[start..end];
        let (mut imin, mut imax) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[imin].1 {
                imin = i;
            }
            if p.1 > chunk[imax].1 {
                imax = i;
            }
        }
        let mut keep = vec![0, imin, imax, chunk.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| chunk[i]));
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_splits_and_cuts() {
        let r = Rect::new((0.0, 10.0), (0.0, 1.0));
        let pts = [(0.0, 0.5), (5.0, 2.0), (10.0, 0.5)].map(Some);
        let lines = clip_polylines(pts, &r);
        assert_eq!(lines.len(), 2);
        assert!(lines.iter().flatten().all(|p| r.contains(*p)));
        let gap = [Some((1.0, 0.5)), None, Some((2.0, 0.5)), Some((3.0, 0.5))];
        let lines = clip_polylines(gap, &r);
        assert_eq!(lines, vec![vec![(1.0, 0.5)], vec![(2.0, 0.5), (3.0, 0.5)]]);
    }

    #[test]
    fn decimation_keeps_extremes() {
        let pts: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, (i % 97) as f64)).collect();
        let d = decimate(&pts, 100);
        assert!(d.len() <= 400);
        assert_eq!(d.iter().map(|p| p.1).fold(f64::MIN, f64::max), 96.0);
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
    }
}
