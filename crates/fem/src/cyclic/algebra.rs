//! Harmonic algebra: the weights, dual transform, expansion, cross product
//! and point values that let a caller work in harmonic coefficients
//! without forming full-space vectors.

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::Cyclic;

impl Cyclic {
    /// Number of harmonics, N/2 + 1 (h = 0 … ⌊N/2⌋).
    pub fn harmonic_count(&self) -> usize {
        self.sectors / 2 + 1
    }

    /// Length of a coefficient vector of harmonic h: `ns` for the real
    /// harmonics (h = 0, N/2), `2 ns` (`[x; y]`) for the others.
    pub fn harmonic_dim(&self, h: usize) -> usize {
        if self.is_real(h) {
            self.slots
        } else {
            2 * self.slots
        }
    }

    /// `c_h` of `uᵀ A v = Σ_h c_h ẑ_uᵀ A_h ẑ_v`: N for the real
    /// harmonics, N/2 for the others.
    pub fn harmonic_weight(&self, h: usize) -> f64 {
        let n = self.sectors as f64;
        if self.is_real(h) {
            n
        } else {
            0.5 * n
        }
    }

    /// Dual transform of a vector `g` of the system (a load, or `A v`):
    /// `ǧ_h = [Σ_k g_loc(k) cos(2π h k/N); −Σ_k g_loc(k) sin(2π h k/N)]`
    /// for every harmonic, so that `uᵀ g = Σ_h ẑ_hᵀ ǧ_h` for a field with
    /// coefficients ẑ. The coefficients of a field from its values are
    /// `ǧ_h / c_h`.
    pub fn dual(&self, g: &[f64]) -> Vec<Vec<f64>> {
        let n = self.sectors;
        let ns = self.slots;
        let loc = self.to_local(g);
        // One FFT of length N per slot (forward: X_h = Σ_k x_k e^{−i2πhk/N},
        // so Re X_h = Σ x cos and Im X_h = −Σ x sin).
        let fft = rustfft::FftPlanner::<f64>::new().plan_fft_forward(n);
        let mut buf: Vec<rustfft::num_complex::Complex<f64>> = loc
            .iter()
            .map(|&x| rustfft::num_complex::Complex::new(x, 0.0))
            .collect();
        fft.process(&mut buf);
        (0..self.harmonic_count())
            .map(|h| {
                let real = self.is_real(h);
                let mut v = vec![0.0; self.harmonic_dim(h)];
                for s in 0..ns {
                    let x = buf[s * n + h];
                    v[s] = x.re;
                    if !real {
                        v[ns + s] = x.im;
                    }
                }
                v
            })
            .collect()
    }

    /// Adds the field of harmonic h with coefficients `z` to `out`
    /// (system DOF order).
    pub fn expand_add(&self, h: usize, z: &[f64], out: &mut [f64]) {
        self.expand_scaled_add(h, z, 1.0, out);
    }

    /// The harmonic parts of `e × u` (node by node, on translations and
    /// rotations; e a constant vector in global axes) for the part of u
    /// in harmonic h with coefficients `z`: harmonics h and h ± 1.
    ///
    /// In the axes of sector k, `R_kᵀ(e × R_k u_loc) = (R_kᵀ e) × u_loc`,
    /// and with a unit axis `a`, `p ⟂ a`, `q = a × p`:
    /// `R_kᵀ e = (e·a) a + Re(w e^{i2πk/N})`, `w = (e·p − i e·q)(p + i q)`.
    /// With `Z = x + i y`, `u_loc(k) = Re(Z e^{i2πhk/N})`, so
    /// `e × u` has `(e·a) a × Z` in h, `½ w × Z` in h + 1 and `½ w̄ × Z`
    /// in h − 1 (indices folded into 0 … N/2 with conjugation).
    pub fn cross(&self, e: [f64; 3], h: usize, z: &[f64]) -> Vec<(usize, Vec<f64>)> {
        type C3 = [(f64, f64); 3];
        let ns = self.slots;
        let n = self.sectors as i64;
        let e = Vector3::from(e);
        let a = self.axis.axis;
        let trial = if a[0].abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let p = a.cross(&trial).normalize();
        let q = a.cross(&p);
        let alpha = e.dot(&a);
        let (beta, gamma) = (e.dot(&p), e.dot(&q));
        // w = (β − iγ)(p + iq)
        let w: C3 = [0, 1, 2].map(|i| (beta * p[i] + gamma * q[i], beta * q[i] - gamma * p[i]));
        let wbar: C3 = w.map(|(re, im)| (re, -im));
        let axial: C3 = [0, 1, 2].map(|i| (alpha * a[i], 0.0));
        let ccross = |u: &C3, v: &C3| -> C3 {
            let mul = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
            let sub = |x: (f64, f64), y: (f64, f64)| (x.0 - y.0, x.1 - y.1);
            [
                sub(mul(u[1], v[2]), mul(u[2], v[1])),
                sub(mul(u[2], v[0]), mul(u[0], v[2])),
                sub(mul(u[0], v[1]), mul(u[1], v[0])),
            ]
        };
        let real_in = self.is_real(h);
        let mut out: Vec<(usize, Vec<f64>)> = Vec::new();
        for (g, factor, vec) in [
            (h as i64, 1.0, &axial),
            (h as i64 + 1, 0.5, &w),
            (h as i64 - 1, 0.5, &wbar),
        ] {
            if g == h as i64 && alpha == 0.0 {
                continue;
            }
            if g != h as i64 && beta == 0.0 && gamma == 0.0 {
                continue;
            }
            // Fold g into 0 … N/2: Re(Y e^{igφ}) = Re(Ȳ e^{−igφ}).
            let (gf, conj) = if g < 0 {
                (-g, true)
            } else if g > n / 2 {
                (n - g, true)
            } else {
                (g, false)
            };
            let gf = gf as usize;
            let real_out = self.is_real(gf);
            let dim = if real_out { ns } else { 2 * ns };
            let idx = match out.iter().position(|(hh, _)| *hh == gf) {
                Some(i) => i,
                None => {
                    out.push((gf, vec![0.0; dim]));
                    out.len() - 1
                }
            };
            let dst = &mut out[idx].1;
            for s0 in (0..ns).step_by(3) {
                let zz: C3 = [0, 1, 2].map(|i| {
                    let x = z[s0 + i];
                    let y = if real_in { 0.0 } else { z[ns + s0 + i] };
                    (x, y)
                });
                let y = ccross(vec, &zz);
                for i in 0..3 {
                    let (re, im) = y[i];
                    let im = if conj { -im } else { im };
                    dst[s0 + i] += factor * re;
                    if !real_out {
                        dst[ns + s0 + i] += factor * im;
                    }
                }
            }
        }
        out.sort_by_key(|(hh, _)| *hh);
        out
    }

    /// The value at system DOF `dof` of the field of harmonic h with
    /// coefficients `z` (`where_of` is [`Self::slot_of`]).
    pub fn value_at(&self, h: usize, z: &[f64], where_of: &[(usize, usize)], dof: usize) -> f64 {
        let n = self.sectors;
        let ns = self.slots;
        let (s, k) = where_of[dof];
        let s0 = s - s % 3;
        let ang = 2.0 * PI * ((h * k) % n) as f64 / n as f64;
        let (sn, cs) = ang.sin_cos();
        let real = self.is_real(h);
        let r = &self.rot[k];
        let c = s % 3;
        (0..3)
            .map(|i| {
                let l = if real {
                    z[s0 + i] * cs
                } else {
                    z[s0 + i] * cs - z[ns + s0 + i] * sn
                };
                r[(c, i)] * l
            })
            .sum()
    }

    /// Harmonic and sector of each system DOF: `(slot, sector)`.
    pub fn slot_of(&self) -> Vec<(usize, usize)> {
        self.where_of()
            .into_iter()
            .map(|(s, k)| (s as usize, k as usize))
            .collect()
    }

    /// Expand a harmonic vector (`ns` or `[x; y]` of `2ns`) into the global
    /// vector `out`, scaled by `scale`.
    pub(super) fn expand(&self, h: usize, phi: &[f64], scale: f64, out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        self.expand_scaled_add(h, phi, scale, out);
    }

    /// `out += scale ·` the field of harmonic h with coefficients `phi`
    /// (every DOF of the system is written by exactly one slot and sector).
    fn expand_scaled_add(&self, h: usize, phi: &[f64], scale: f64, out: &mut [f64]) {
        let n = self.sectors;
        let ns = self.slots;
        let real = self.is_real(h);
        let trig: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let (sn, cs) = (2.0 * PI * ((h * k) % n) as f64 / n as f64).sin_cos();
                (cs, sn)
            })
            .collect();
        for s0 in (0..ns).step_by(3) {
            for (k, &(cs, sn)) in trig.iter().enumerate() {
                let l = Vector3::from_fn(|j, _| {
                    scale
                        * if real {
                            phi[s0 + j] * cs
                        } else {
                            phi[s0 + j] * cs - phi[ns + s0 + j] * sn
                        }
                });
                let g = self.rot[k] * l;
                for i in 0..3 {
                    out[self.dof_of[(s0 + i) * n + k]] += g[i];
                }
            }
        }
    }
}
