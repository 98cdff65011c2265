//! The support polygon of the stance feet in plane coordinates: a point, a segment (trot) or
//! a convex hull, shrunk by a margin, and the clamp of a desired ZMP into it.

use nalgebra::Vector2;
use shared_types::LEGS;

pub(crate) fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Closest point of segment [a, b] to p.
fn onto_segment(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
    let d = b - a;
    let l2 = d.norm_squared();
    if l2 < 1e-12 {
        return *a;
    }
    a + d * ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
}

/// Convex support polygon in the plane's (t1, t2) coordinates: 1 to 4 vertices,
/// counter-clockwise; 2 vertices is a segment (a trot's diagonal).
#[derive(Debug, Clone, Copy)]
pub struct SupportPolygon {
    vertices: [Vector2<f64>; LEGS],
    len: usize,
}

impl SupportPolygon {
    /// Convex hull of the stance feet, shrunk inwards by `margin` (a segment is shortened at
    /// both ends; a polygon too small for the margin shrinks to its centroid). `None` if no
    /// foot is in stance.
    pub fn new(feet: &[Vector2<f64>; LEGS], stance: &[bool; LEGS], margin: f64) -> Option<Self> {
        let mut pts = [Vector2::zeros(); LEGS];
        let mut n = 0;
        for (p, _) in feet.iter().zip(stance).filter(|(_, s)| **s) {
            pts[n] = *p;
            n += 1;
        }
        if n == 0 {
            return None;
        }
        let hull = Self::hull(&mut pts[..n]);
        Some(hull.shrunk(margin))
    }

    /// Andrew's monotone chain on at most 4 points (fixed arrays: no heap).
    fn hull(pts: &mut [Vector2<f64>]) -> Self {
        pts.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        let n = pts.len();
        let mut out = [Vector2::zeros(); 2 * LEGS + 1];
        let mut k = 0;
        // Lower hull, then upper (never popping into the lower one); collinear and duplicate
        // points dropped (cross <= eps).
        for &pt in pts.iter() {
            while k >= 2 && cross2(&(out[k - 1] - out[k - 2]), &(pt - out[k - 2])) <= 1e-12 {
                k -= 1;
            }
            out[k] = pt;
            k += 1;
        }
        let lower = k + 1;
        for &pt in pts[..n.saturating_sub(1)].iter().rev() {
            while k >= lower && cross2(&(out[k - 1] - out[k - 2]), &(pt - out[k - 2])) <= 1e-12 {
                k -= 1;
            }
            out[k] = pt;
            k += 1;
        }
        // The chain ends with the first point again; a single point gives [p, p].
        let len = if k > 1 { k - 1 } else { k };
        let mut vertices = [Vector2::zeros(); LEGS];
        let len = len.min(LEGS);
        vertices[..len].copy_from_slice(&out[..len]);
        if len == 2 && (vertices[1] - vertices[0]).norm_squared() < 1e-12 {
            return Self { vertices, len: 1 };
        }
        Self { vertices, len }
    }

    fn shrunk(self, margin: f64) -> Self {
        let mut out = self;
        match self.len {
            1 => {}
            2 => {
                let (a, b) = (self.vertices[0], self.vertices[1]);
                let l = (b - a).norm();
                if l > 2.0 * margin {
                    let u = (b - a) / l;
                    out.vertices[0] = a + u * margin;
                    out.vertices[1] = b - u * margin;
                } else {
                    out.vertices[0] = (a + b) / 2.0;
                    out.len = 1;
                }
            }
            n => {
                // Each edge moved inwards by the margin; new vertex = meeting of the moved
                // edges before and after it.
                let v = &self.vertices;
                let mut ok = true;
                for i in 0..n {
                    let (prev, next) = (v[(i + n - 1) % n], v[(i + 1) % n]);
                    let (d0, d1) = ((v[i] - prev).normalize(), (next - v[i]).normalize());
                    let (n0, n1) = (Vector2::new(-d0.y, d0.x), Vector2::new(-d1.y, d1.x));
                    let (p0, p1) = (prev + n0 * margin, v[i] + n1 * margin);
                    let den = cross2(&d0, &d1);
                    if den.abs() < 1e-9 {
                        ok = false;
                        break;
                    }
                    let s = cross2(&(p1 - p0), &d1) / den;
                    out.vertices[i] = p0 + d0 * s;
                }
                // The margin is too large if an edge flipped direction.
                ok = ok
                    && (0..n).all(|i| {
                        let old = v[(i + 1) % n] - v[i];
                        let new = out.vertices[(i + 1) % n] - out.vertices[i];
                        old.dot(&new) > 0.0
                    });
                if !ok {
                    let c = v[..n].iter().sum::<Vector2<f64>>() / n as f64;
                    out.vertices[0] = c;
                    out.len = 1;
                }
            }
        }
        out
    }

    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices[..self.len]
    }

    /// True if `p` is in the polygon (within `tol`, m).
    pub fn contains(&self, p: &Vector2<f64>, tol: f64) -> bool {
        (self.clamp(p) - p).norm() <= tol
    }

    /// The point of the polygon closest to `p` (`p` itself if inside).
    pub fn clamp(&self, p: &Vector2<f64>) -> Vector2<f64> {
        let v = self.vertices();
        match v.len() {
            1 => v[0],
            2 => onto_segment(p, &v[0], &v[1]),
            n => {
                let inside = (0..n).all(|i| cross2(&(v[(i + 1) % n] - v[i]), &(p - v[i])) >= 0.0);
                if inside {
                    return *p;
                }
                let mut best = v[0];
                let mut best_d = f64::INFINITY;
                for i in 0..n {
                    let q = onto_segment(p, &v[i], &v[(i + 1) % n]);
                    let d = (q - p).norm_squared();
                    if d < best_d {
                        (best, best_d) = (q, d);
                    }
                }
                best
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A1-like stance feet in plane coordinates (FR, FL, RR, RL).
    fn feet() -> [Vector2<f64>; LEGS] {
        [(0.18, -0.13), (0.18, 0.13), (-0.18, -0.13), (-0.18, 0.13)]
            .map(|(x, y)| Vector2::new(x, y))
    }

    #[test]
    fn polygon_hull_shrink_and_degenerate_cases() {
        let f = feet();
        // Feet in any order give the same counter-clockwise rectangle, shrunk by the margin.
        let p = SupportPolygon::new(&f, &[true; 4], 0.02).unwrap();
        assert_eq!(p.vertices().len(), 4);
        for v in p.vertices() {
            assert!((v.x.abs() - 0.16).abs() < 1e-12 && (v.y.abs() - 0.11).abs() < 1e-12);
        }
        assert!(p.contains(&Vector2::new(0.159, 0.109), 0.0));
        assert!(!p.contains(&Vector2::new(0.17, 0.0), 1e-3));
        // Three feet: a triangle; one foot: a point; no feet: none; too large a margin: centroid.
        assert_eq!(
            SupportPolygon::new(&f, &[true, true, true, false], 0.0)
                .unwrap()
                .vertices()
                .len(),
            3
        );
        let one = SupportPolygon::new(&f, &[false, false, true, false], 0.02).unwrap();
        assert_eq!(one.clamp(&Vector2::new(1.0, 1.0)), f[2]);
        assert!(SupportPolygon::new(&f, &[false; 4], 0.02).is_none());
        let tiny = SupportPolygon::new(&f, &[true; 4], 0.15).unwrap();
        assert_eq!(tiny.vertices(), &[Vector2::zeros()]);
        // A segment is shortened at both ends.
        let seg = SupportPolygon::new(&f, &[true, false, false, true], 0.02).unwrap();
        let len = (seg.vertices()[1] - seg.vertices()[0]).norm();
        assert!((len - ((0.36f64).powi(2) + 0.26f64.powi(2)).sqrt() + 0.04).abs() < 1e-12);
    }
}
