//! Measurements on a world that do not advance it: per-contact forces, average stress,
//! coordination number, porosity.

use super::models::{BreakList, ContactForce, Kinematics};
use super::world::World;

impl World {
    /// The force of contact `k` in the current state, without changing its history (the law is
    /// evaluated on a copy with a zero displacement increment).
    pub fn contact_force(&self, k: usize) -> ContactForce {
        let c = &self.contacts[k];
        let (i, j) = (c.i as usize, c.j as usize);
        let (_, n, overlap, theta_rel) = self.pair_geometry(i, j);
        let p = &self.particles;
        let kin = Kinematics {
            nx: n[0],
            ny: n[1],
            overlap,
            di: p.radius[i] - 0.5 * overlap,
            dj: p.radius[j] - 0.5 * overlap,
            dux: 0.0,
            duy: 0.0,
            dus: 0.0,
            theta_rel,
        };
        let mut law = c.law;
        let mut brk = BreakList::default();
        law.force(&kin, &self.materials, &mut brk).0
    }

    /// Average stress (Pa, compression positive) of the discs whose centres lie in the
    /// axis-aligned box `[x0, x1] x [y0, y1]`: `sigma = (1/V) sum_c F_j (x) l_c` over contacts with
    /// both discs inside, `F_j` the force on j and `l_c = x_j - x_i`, `V` the box area times the
    /// thickness. Returns `[s_xx, s_yy, s_xy]`.
    pub fn average_stress(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> [f64; 3] {
        let p = &self.particles;
        let inside = |q: usize| p.x[q] >= x0 && p.x[q] <= x1 && p.y[q] >= y0 && p.y[q] <= y1;
        let mut s = [0.0; 3];
        for k in 0..self.contacts.len() {
            let c = &self.contacts[k];
            let (i, j) = (c.i as usize, c.j as usize);
            if !(inside(i) && inside(j)) {
                continue;
            }
            let f = self.contact_force(k);
            let l = [p.x[j] - p.x[i], p.y[j] - p.y[i]];
            s[0] += f.fx * l[0];
            s[1] += f.fy * l[1];
            s[2] += 0.5 * (f.fx * l[1] + f.fy * l[0]);
        }
        let v = (x1 - x0) * (y1 - y0) * self.thickness;
        [s[0] / v, s[1] / v, s[2] / v]
    }

    /// Number of touching neighbours (overlap > 0) or bonds of each disc.
    pub fn contact_counts(&self) -> Vec<u32> {
        self.neighbour_counts(0.0)
    }

    /// Number of neighbours closer than `gap` (surface to surface) or bonded, per disc. Only
    /// pairs in the neighbour list are seen, so `gap` must be below the skin.
    pub fn neighbour_counts(&self, gap: f64) -> Vec<u32> {
        let mut n = vec![0u32; self.particles.len()];
        for c in &self.contacts {
            let (_, _, overlap, _) = self.pair_geometry(c.i as usize, c.j as usize);
            if overlap > -gap || c.law.is_bonded() {
                n[c.i as usize] += 1;
                n[c.j as usize] += 1;
            }
        }
        n
    }

    /// Mean coordination number: twice the touching-or-bonded contacts per disc.
    pub fn coordination_number(&self) -> f64 {
        let n = self.particles.len();
        if n == 0 {
            return 0.0;
        }
        self.contact_counts().iter().map(|&c| c as f64).sum::<f64>() / n as f64
    }

    /// Porosity of the box `[x0, x1] x [y0, y1]` measured on the union of the discs (overlaps
    /// counted once), by sampling a regular grid of `samples x samples` points.
    pub fn porosity(&self, x0: f64, x1: f64, y0: f64, y1: f64, samples: usize) -> f64 {
        let p = &self.particles;
        let rmax = p.max_radius();
        let h = 2.0 * rmax;
        let nx = ((x1 - x0) / h).ceil().max(1.0) as usize;
        let ny = ((y1 - y0) / h).ceil().max(1.0) as usize;
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for q in 0..p.len() {
            let cx = ((p.x[q] - x0) / h).floor();
            let cy = ((p.y[q] - y0) / h).floor();
            if cx >= 0.0 && cy >= 0.0 && (cx as usize) < nx && (cy as usize) < ny {
                cells[cy as usize * nx + cx as usize].push(q as u32);
            }
        }
        let mut solid = 0usize;
        for a in 0..samples {
            for b in 0..samples {
                let x = x0 + (a as f64 + 0.5) / samples as f64 * (x1 - x0);
                let y = y0 + (b as f64 + 0.5) / samples as f64 * (y1 - y0);
                let cx = ((x - x0) / h).floor() as isize;
                let cy = ((y - y0) / h).floor() as isize;
                let mut hit = false;
                'search: for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (xx, yy) = (cx + dx, cy + dy);
                        if xx < 0 || yy < 0 || xx >= nx as isize || yy >= ny as isize {
                            continue;
                        }
                        for &q in &cells[yy as usize * nx + xx as usize] {
                            let q = q as usize;
                            let (ddx, ddy) = (x - p.x[q], y - p.y[q]);
                            if ddx * ddx + ddy * ddy < p.radius[q] * p.radius[q] {
                                hit = true;
                                break 'search;
                            }
                        }
                    }
                }
                solid += hit as usize;
            }
        }
        1.0 - solid as f64 / (samples * samples) as f64
    }
}
