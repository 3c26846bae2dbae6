//! Andrews' squeezing mechanism, index-3 formulation of the Bari IVP test
//! set (Mazzia, Magherini, Iavernaro, *Test Set for IVP Solvers*, problem
//! "andrews"; from Hairer & Wanner, *Solving ODEs II*, ch. VII, and the
//! *Multibody Systems Handbook*, Schiehlen 1990). Seven angles
//! q = (β, Θ, γ, Φ, δ, Ω, ε) \[rad\], six loop-closure constraints, a drive
//! torque and one spring; no gravity; t ∈ \[0, 0.03\] s.

use crate::dae::{Dae, DaePoint, DaeSizes, MatrixFactors};
use crate::sparse::Stamp;

const M1: f64 = 0.04325;
const M2: f64 = 0.00365;
const M3: f64 = 0.02373;
const M4: f64 = 0.00706;
const M5: f64 = 0.07050;
const M6: f64 = 0.00706;
const M7: f64 = 0.05498;
const I1: f64 = 2.194e-6;
const I2: f64 = 4.410e-7;
const I3: f64 = 5.255e-6;
const I4: f64 = 5.667e-7;
const I5: f64 = 1.169e-5;
const I6: f64 = 5.667e-7;
const I7: f64 = 1.912e-5;
const XA: f64 = -0.06934;
const YA: f64 = -0.00227;
const XB: f64 = -0.03635;
const YB: f64 = 0.03273;
const XC: f64 = 0.014;
const YC: f64 = 0.072;
const D: f64 = 28e-3;
const DA: f64 = 115e-4;
const E: f64 = 2e-2;
const EA: f64 = 1421e-5;
const RR: f64 = 7e-3;
const RA: f64 = 92e-5;
const L0: f64 = 7785e-5;
const C0: f64 = 4530.0;
const SS: f64 = 35e-3;
const SA: f64 = 1874e-5;
const SB: f64 = 1043e-5;
const SC: f64 = 18e-3;
const SD: f64 = 2e-2;
const TA: f64 = 2308e-5;
const TB: f64 = 916e-5;
const U: f64 = 4e-2;
const UA: f64 = 1228e-5;
const UB: f64 = 449e-5;
const ZF: f64 = 2e-2;
const ZT: f64 = 4e-2;
const FA: f64 = 1421e-5;
const MOM: f64 = 33e-3;

/// Andrews' squeezing mechanism as a vector-space [`Dae`] (7 angles, 6
/// constraints).
#[derive(Debug, Clone, Copy, Default)]
pub struct Andrews;

impl Andrews {
    /// Consistent initial angles q(0) \[rad\] (test set); q̇(0) = 0.
    pub const Q0: [f64; 7] = [
        -0.061_713_890_014_276_45,
        0.0,
        0.455_279_819_163_070_4,
        0.222_668_390_165_885_9,
        0.487_364_979_543_842_55,
        -0.222_668_390_165_885_9,
        1.230_547_444_549_821_2,
    ];
    /// Consistent initial accelerations \[rad/s²\] (test set).
    pub const VDOT0: [f64; 7] = [
        14_222.443_919_954_114,
        -10_666.832_939_965_585,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    /// Consistent initial multipliers (test set).
    pub const LAMBDA0: [f64; 6] = [
        98.566_870_396_241_09,
        -6.122_688_344_255_663,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    /// End of the test interval \[s\].
    pub const T_END: f64 = 0.03;
    /// Published reference q(0.03) \[rad\] (test set, `andsoln`; PSIDE,
    /// rtol = atol = 1e-14).
    pub const Q_REF: [f64; 7] = [
        0.158_107_711_962_990_4e2,
        -0.157_563_710_598_429_8e2,
        0.408_222_401_307_310_1e-1,
        -0.534_730_116_322_694_8,
        0.524_409_965_880_530_4,
        0.534_730_116_322_694_8,
        0.104_808_074_104_226_3e1,
    ];

    fn mass(q: &[f64]) -> [[f64; 7]; 7] {
        let (th, ph, om) = (q[1], q[3], q[5]);
        let mut m = [[0.0; 7]; 7];
        m[0][0] = M1 * RA * RA + M2 * (RR * RR - 2.0 * DA * RR * th.cos() + DA * DA) + I1 + I2;
        m[1][0] = M2 * (DA * DA - DA * RR * th.cos()) + I2;
        m[1][1] = M2 * DA * DA + I2;
        m[2][2] = M3 * (SA * SA + SB * SB) + I3;
        let ee = E - EA;
        m[3][3] = M4 * ee * ee + I4;
        m[4][3] = M4 * (ee * ee + ZT * ee * ph.sin()) + I4;
        m[4][4] = M4 * (ZT * ZT + 2.0 * ZT * ee * ph.sin() + ee * ee)
            + M5 * (TA * TA + TB * TB)
            + I4
            + I5;
        let zz = ZF - FA;
        m[5][5] = M6 * zz * zz + I6;
        m[6][5] = M6 * (zz * zz - U * zz * om.sin()) + I6;
        m[6][6] =
            M6 * (zz * zz - 2.0 * U * zz * om.sin() + U * U) + M7 * (UA * UA + UB * UB) + I6 + I7;
        m[0][1] = m[1][0];
        m[3][4] = m[4][3];
        m[5][6] = m[6][5];
        m
    }

    fn forces(q: &[f64], v: &[f64]) -> [f64; 7] {
        let (th, ga, ph, om) = (q[1], q[2], q[3], q[5]);
        let (bep, thp, php, dep, omp, epp) = (v[0], v[1], v[3], v[4], v[5], v[6]);
        let xd = SD * ga.cos() + SC * ga.sin() + XB;
        let yd = SD * ga.sin() - SC * ga.cos() + YB;
        let lang = ((xd - XC).powi(2) + (yd - YC).powi(2)).sqrt();
        let force = -C0 * (lang - L0) / lang;
        let fx = force * (xd - XC);
        let fy = force * (yd - YC);
        let ee = E - EA;
        let zz = ZF - FA;
        [
            MOM - M2 * DA * RR * thp * (thp + 2.0 * bep) * th.sin(),
            M2 * DA * RR * bep * bep * th.sin(),
            fx * (SC * ga.cos() - SD * ga.sin()) + fy * (SD * ga.cos() + SC * ga.sin()),
            M4 * ZT * ee * dep * dep * ph.cos(),
            -M4 * ZT * ee * php * (php + 2.0 * dep) * ph.cos(),
            -M6 * U * zz * epp * epp * om.cos(),
            M6 * U * zz * omp * (omp + 2.0 * epp) * om.cos(),
        ]
    }

    /// Constraint Jacobian G = ∂g/∂q (6 × 7).
    fn jacobian(q: &[f64]) -> [[f64; 7]; 6] {
        let (be, th, ga, ph, de, om, ep) = (q[0], q[1], q[2], q[3], q[4], q[5], q[6]);
        let sbt = D * (be + th).sin();
        let cbt = D * (be + th).cos();
        let gx = [-RR * be.sin() + sbt, sbt];
        let gy = [RR * be.cos() - cbt, -cbt];
        let mut g = [[0.0; 7]; 6];
        for r in 0..3 {
            g[2 * r][0] = gx[0];
            g[2 * r][1] = gx[1];
            g[2 * r + 1][0] = gy[0];
            g[2 * r + 1][1] = gy[1];
        }
        g[0][2] = -SS * ga.cos();
        g[1][2] = -SS * ga.sin();
        g[2][3] = -E * (ph + de).cos();
        g[2][4] = -E * (ph + de).cos() + ZT * de.sin();
        g[3][3] = -E * (ph + de).sin();
        g[3][4] = -E * (ph + de).sin() - ZT * de.cos();
        g[4][5] = ZF * (om + ep).sin();
        g[4][6] = ZF * (om + ep).sin() - U * ep.cos();
        g[5][5] = -ZF * (om + ep).cos();
        g[5][6] = -ZF * (om + ep).cos() - U * ep.sin();
        g
    }

    fn residual(q: &[f64], v: &[f64], w: &[f64], lam: &[f64], r: &mut [f64]) {
        let m = Self::mass(q);
        let f = Self::forces(q, v);
        let g = Self::jacobian(q);
        for i in 0..7 {
            let mut s = -f[i];
            for j in 0..7 {
                s += m[i][j] * w[j];
            }
            for (k, gk) in g.iter().enumerate() {
                s += gk[i] * lam[k];
            }
            r[i] = s;
        }
    }
}

impl Dae for Andrews {
    fn sizes(&self) -> DaeSizes {
        DaeSizes {
            n_q: 7,
            n_v: 7,
            n_c: 6,
        }
    }

    fn retract_into(&self, q: &[f64], dv: &[f64], q_out: &mut [f64]) {
        for i in 0..7 {
            q_out[i] = q[i] + dv[i];
        }
    }

    fn residual_into(&self, x: &DaePoint<'_>, r: &mut [f64]) {
        Self::residual(x.q, x.v, x.vdot, x.lambda, r);
    }

    fn constraints_into(&self, _t: f64, q: &[f64], g: &mut [f64]) {
        let (be, th, ga, ph, de, om, ep) = (q[0], q[1], q[2], q[3], q[4], q[5], q[6]);
        let x0 = RR * be.cos() - D * (be + th).cos();
        let y0 = RR * be.sin() - D * (be + th).sin();
        g[0] = x0 - SS * ga.sin() - XB;
        g[1] = y0 + SS * ga.cos() - YB;
        g[2] = x0 - E * (ph + de).sin() - ZT * de.cos() - XA;
        g[3] = y0 + E * (ph + de).cos() - ZT * de.sin() - YA;
        g[4] = x0 - ZF * (om + ep).cos() - U * ep.sin() - XA;
        g[5] = y0 - ZF * (om + ep).sin() + U * ep.cos() - YA;
    }

    /// Mass matrix analytic; `∂r/∂q` and `∂r/∂v` by central differences of
    /// the residual (dense 7 × 7; they only shape the Newton matrix).
    fn tangent_matrix(&self, x: &DaePoint<'_>, f: MatrixFactors, stamp: &mut Stamp) {
        let (q, v, vdot, lambda) = (x.q, x.v, x.vdot, x.lambda);
        let m = Self::mass(q);
        let mut k = [[0.0; 7]; 7];
        let mut c = [[0.0; 7]; 7];
        if !stamp.is_recording() && (f.stiffness != 0.0 || f.damping != 0.0) {
            let mut qp = [0.0; 7];
            let mut vp = [0.0; 7];
            qp.copy_from_slice(&q[..7]);
            vp.copy_from_slice(&v[..7]);
            let (mut rp, mut rm) = ([0.0; 7], [0.0; 7]);
            for j in 0..7 {
                let hq = 1e-7 * (1.0 + q[j].abs());
                qp[j] = q[j] + hq;
                Self::residual(&qp, v, vdot, lambda, &mut rp);
                qp[j] = q[j] - hq;
                Self::residual(&qp, v, vdot, lambda, &mut rm);
                qp[j] = q[j];
                for i in 0..7 {
                    k[i][j] = (rp[i] - rm[i]) / (2.0 * hq);
                }
                let hv = 1e-7 * (1.0 + v[j].abs());
                vp[j] = v[j] + hv;
                Self::residual(q, &vp, vdot, lambda, &mut rp);
                vp[j] = v[j] - hv;
                Self::residual(q, &vp, vdot, lambda, &mut rm);
                vp[j] = v[j];
                for i in 0..7 {
                    c[i][j] = (rp[i] - rm[i]) / (2.0 * hv);
                }
            }
        }
        for j in 0..7 {
            for i in 0..7 {
                stamp.add(
                    i,
                    j,
                    f.mass * m[i][j] + f.damping * c[i][j] + f.stiffness * k[i][j],
                );
            }
        }
    }

    fn constraint_jacobian(&self, _t: f64, q: &[f64], stamp: &mut Stamp) {
        let g = Self::jacobian(q);
        for (i, gi) in g.iter().enumerate() {
            for (j, gij) in gi.iter().enumerate() {
                stamp.add(i, j, *gij);
            }
        }
    }
}
