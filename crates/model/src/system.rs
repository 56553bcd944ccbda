//! The bogie-track model (the paper's eqs. 7-12, DESIGN section 5) in second-order and
//! state-space form.
//!
//! Degrees of freedom `p = [z_b, theta_b, z_w1, z_w2, z_r1, z_r2]` (m, rad), positive upwards,
//! pitch positive when the frame end above axle 1 (at `+a_b`) rises. Motion about static
//! equilibrium: `M p'' + C p' + K p = G [eta1, eta2]^T` (the static load F_s drops out).
//! State `q = [p; p']`, `q' = A q + B u` with `u = [eta1, eta2]` in m.
//! Outputs `y = C_y q + D_y u`, m/s^2, in channel order: axle1 = z_w1'', axle2 = z_w2'',
//! frame1 = z_b'' + a_b theta_b'', frame2 = z_b'' - a_b theta_b''.

use super::ModelError;
use bogieval_core::config::VehicleParams;
use nalgebra::{SMatrix, SVector};

/// 6 x 6 matrices of the second-order form.
pub type Mat6 = SMatrix<f64, 6, 6>;
/// The 12 x 12 state matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;
/// A 12-state vector.
pub type Vec12 = SVector<f64, 12>;

/// Names of the degrees of freedom, in `p` order.
pub const DOF_NAMES: [&str; 6] = ["z_b", "theta_b", "z_w1", "z_w2", "z_r1", "z_r2"];

/// The model's matrices, built once from the vehicle parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct BogieSystem {
    /// Half wheelbase a_b, m.
    pub a_b: f64,
    /// Mass matrix (kg, kg m^2).
    pub m: Mat6,
    /// Damping matrix.
    pub c: Mat6,
    /// Stiffness matrix (symmetric).
    pub k: Mat6,
    /// Input matrix: forces per m of eta1, eta2.
    pub g: SMatrix<f64, 6, 2>,
    /// State matrix of eq. 12.
    pub a: Mat12,
    /// State input matrix.
    pub b: SMatrix<f64, 12, 2>,
    /// Output matrix on the state (4 outputs in channel order).
    pub cy: SMatrix<f64, 4, 12>,
    /// Output matrix on the input (the contact term in the axle accelerations).
    pub dy: SMatrix<f64, 4, 2>,
    /// Output selection on the accelerations p'': y = S p''.
    pub s: SMatrix<f64, 4, 6>,
}

fn check(name: &str, v: f64, allow_zero: bool) -> Result<(), ModelError> {
    let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
    if ok {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: format!("vehicle.{name}"),
            value: v,
            expected: if allow_zero {
                "a finite number >= 0".into()
            } else {
                "a finite number > 0".into()
            },
        })
    }
}

/// Parameters that govern each degree of freedom (for the stability error).
const DOF_PARAMS: [&str; 6] = [
    "vehicle.bogie_mass_kg, vehicle.suspension_stiffness_n_per_m, vehicle.suspension_damping_n_s_per_m",
    "vehicle.bogie_pitch_inertia_kg_m2, vehicle.wheelbase_m, vehicle.suspension_stiffness_n_per_m, vehicle.suspension_damping_n_s_per_m",
    "vehicle.wheelset_mass_kg, vehicle.suspension_damping_n_s_per_m, vehicle.contact_stiffness_n_per_m",
    "vehicle.wheelset_mass_kg, vehicle.suspension_damping_n_s_per_m, vehicle.contact_stiffness_n_per_m",
    "vehicle.rail_mass_kg, vehicle.rail_stiffness_n_per_m, vehicle.rail_damping_n_s_per_m",
    "vehicle.rail_mass_kg, vehicle.rail_stiffness_n_per_m, vehicle.rail_damping_n_s_per_m",
];

impl BogieSystem {
    /// Build and check the system: parameters must be finite and positive (dampings may be 0),
    /// and the state matrix must have every eigenvalue in the open left half-plane.
    pub fn new(v: &VehicleParams) -> Result<BogieSystem, ModelError> {
        check("bogie_mass_kg", v.bogie_mass_kg, false)?;
        check("wheelset_mass_kg", v.wheelset_mass_kg, false)?;
        check("rail_mass_kg", v.rail_mass_kg, false)?;
        check("wheelbase_m", v.wheelbase_m, false)?;
        check(
            "bogie_pitch_inertia_kg_m2",
            v.bogie_pitch_inertia_kg_m2,
            false,
        )?;
        check(
            "suspension_stiffness_n_per_m",
            v.suspension_stiffness_n_per_m,
            false,
        )?;
        check(
            "suspension_damping_n_s_per_m",
            v.suspension_damping_n_s_per_m,
            true,
        )?;
        check("rail_stiffness_n_per_m", v.rail_stiffness_n_per_m, false)?;
        check("rail_damping_n_s_per_m", v.rail_damping_n_s_per_m, true)?;
        check(
            "contact_stiffness_n_per_m",
            v.contact_stiffness_n_per_m,
            false,
        )?;
        let sys = Self::assemble(v);
        sys.check_stable()?;
        Ok(sys)
    }

    /// The matrices without any check (for tests of the checks).
    pub fn assemble(v: &VehicleParams) -> BogieSystem {
        let a = v.half_wheelbase_m();
        let (kb, cb) = (
            2.0 * v.suspension_stiffness_n_per_m,
            2.0 * v.suspension_damping_n_s_per_m,
        );
        let (kr, cr) = (
            2.0 * v.rail_stiffness_n_per_m,
            2.0 * v.rail_damping_n_s_per_m,
        );
        let kh = 2.0 * v.contact_stiffness_n_per_m;
        let m = Mat6::from_diagonal(&SVector::<f64, 6>::from([
            v.bogie_mass_kg,
            v.bogie_pitch_inertia_kg_m2,
            v.wheelset_mass_kg,
            v.wheelset_mass_kg,
            v.rail_mass_kg,
            v.rail_mass_kg,
        ]));
        // Suspension part (eqs. 7-9): per axle a spring kb between z_w and z_b +- a theta_b.
        let susp = |s: f64| {
            Mat6::from_row_slice(&[
                2.0 * s,
                0.0,
                -s,
                -s,
                0.0,
                0.0, //
                0.0,
                2.0 * s * a * a,
                -s * a,
                s * a,
                0.0,
                0.0, //
                -s,
                -s * a,
                s,
                0.0,
                0.0,
                0.0, //
                -s,
                s * a,
                0.0,
                s,
                0.0,
                0.0, //
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0, //
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ])
        };
        let mut k = susp(kb);
        // Contact kh between z_w and z_r + eta (eqs. 9-10), track kr under z_r (eq. 10).
        for (w, r) in [(2, 4), (3, 5)] {
            k[(w, w)] += kh;
            k[(w, r)] -= kh;
            k[(r, w)] -= kh;
            k[(r, r)] += kh + kr;
        }
        let mut c = susp(cb);
        c[(4, 4)] += cr;
        c[(5, 5)] += cr;
        let mut g = SMatrix::<f64, 6, 2>::zeros();
        g[(2, 0)] = kh;
        g[(4, 0)] = -kh;
        g[(3, 1)] = kh;
        g[(5, 1)] = -kh;

        let minv = Mat6::from_diagonal(&m.diagonal().map(|x| 1.0 / x));
        let mut am = Mat12::zeros();
        am.fixed_view_mut::<6, 6>(0, 6).copy_from(&Mat6::identity());
        am.fixed_view_mut::<6, 6>(6, 0).copy_from(&(-minv * k));
        am.fixed_view_mut::<6, 6>(6, 6).copy_from(&(-minv * c));
        let mut bm = SMatrix::<f64, 12, 2>::zeros();
        bm.fixed_view_mut::<6, 2>(6, 0).copy_from(&(minv * g));

        let mut s = SMatrix::<f64, 4, 6>::zeros();
        s[(0, 2)] = 1.0;
        s[(1, 3)] = 1.0;
        s[(2, 0)] = 1.0;
        s[(2, 1)] = a;
        s[(3, 0)] = 1.0;
        s[(3, 1)] = -a;
        let cy = s * am.fixed_view::<6, 12>(6, 0);
        let dy = s * bm.fixed_view::<6, 2>(6, 0);
        BogieSystem {
            a_b: a,
            m,
            c,
            k,
            g,
            a: am,
            b: bm,
            cy,
            dy,
            s,
        }
    }

    /// The eigenvalues of A (Schur decomposition of the similarity-scaled matrix).
    pub fn eigenvalues(&self) -> Result<Vec<nalgebra::Complex<f64>>, ModelError> {
        // Scale the velocity states by the largest natural frequency so A's entries are of
        // one order (the eigenvalues are unchanged by the similarity).
        let w = self.natural_frequency_scale();
        let mut d = Vec12::repeat(1.0);
        for i in 6..12 {
            d[i] = 1.0 / w;
        }
        let dinv = d.map(|x| 1.0 / x);
        let scaled = Mat12::from_diagonal(&dinv) * self.a * Mat12::from_diagonal(&d);
        let schur = nalgebra::Schur::try_new(scaled, 1e-14, 10_000).ok_or_else(|| {
            ModelError::IllPosed {
                what: "the eigenvalues of the state matrix did not converge".into(),
                parameters: "the vehicle parameters (a value many orders off?)".into(),
            }
        })?;
        Ok(schur.complex_eigenvalues().iter().copied().collect())
    }

    fn natural_frequency_scale(&self) -> f64 {
        (0..6)
            .map(|i| (self.k[(i, i)] / self.m[(i, i)]).sqrt())
            .fold(1.0, f64::max)
    }

    /// Refuse a system that is not asymptotically stable (a mode without stiffness, or one
    /// no damper acts on), naming the degree of freedom that dominates the mode.
    ///
    /// M is diagonal and positive, K and C symmetric (springs and dampers between the masses),
    /// so the energy E = q'ᵀMq'/2 + qᵀKq/2 decays as dE/dt = -q'ᵀCq' <= 0: every eigenvalue
    /// has a real part <= 0 when K is positive definite and C positive semi-definite, and the
    /// system is asymptotically stable unless some free mode of (K, M) has C φ = 0. This is
    /// checked on those symmetric problems in mass-normalised coordinates, which stay accurate
    /// where the eigenvalues of the non-symmetric state matrix do not: with a stiff contact
    /// against a soft track (k_H x20, k_r x5 of the defaults) the modes are 1e3 apart in
    /// frequency and the Schur form gave eigenvalues of real part +7e4 1/s for a passive
    /// system.
    pub fn check_stable(&self) -> Result<(), ModelError> {
        let d = self.m.diagonal().map(|x| 1.0 / x.sqrt());
        let dm = Mat6::from_diagonal(&d);
        let kt = dm * self.k * dm;
        let ct = dm * self.c * dm;
        let unstable = |re: f64, im: f64, v: &SVector<f64, 6>| {
            // Kinetic-energy share of dof i in a mass-normalised mode: v_i^2.
            let dof = (0..6)
                .max_by(|&i, &j| v[i].abs().total_cmp(&v[j].abs()))
                .unwrap_or(0);
            ModelError::Unstable {
                re,
                im,
                dof: DOF_NAMES[dof].to_string(),
                parameters: DOF_PARAMS[dof].to_string(),
            }
        };
        let modes = nalgebra::SymmetricEigen::new(kt);
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&i, &j| modes.eigenvalues[i].total_cmp(&modes.eigenvalues[j]));
        let w2_max = modes.eigenvalues.max().max(0.0);
        let tol = 1e-12 * w2_max.max(1.0);
        for &i in &order {
            let w2 = modes.eigenvalues[i];
            if w2.is_nan() || w2 <= tol {
                let v = modes.eigenvectors.column(i).into_owned();
                return Err(unstable(0.0, w2.max(0.0).sqrt(), &v));
            }
        }
        // Damping of each group of (nearly) equal frequencies: the two axles' modes can
        // coincide, and then any combination of them is a mode.
        let c_scale = ct.abs().max().max(f64::MIN_POSITIVE);
        let mut k = 0;
        while k < 6 {
            let w2 = modes.eigenvalues[order[k]];
            let mut end = k + 1;
            while end < 6 && modes.eigenvalues[order[end]] - w2 <= 1e-9 * w2 {
                end += 1;
            }
            let group: Vec<SVector<f64, 6>> = order[k..end]
                .iter()
                .map(|&i| modes.eigenvectors.column(i).into_owned())
                .collect();
            let n = group.len();
            let cg =
                nalgebra::DMatrix::from_fn(n, n, |a, b| (group[a].transpose() * ct * group[b])[0]);
            let damped = nalgebra::SymmetricEigen::new(cg);
            let (j, c_min) = damped.eigenvalues.iter().copied().enumerate().fold(
                (0, f64::INFINITY),
                |b, (j, c)| if c < b.1 { (j, c) } else { b },
            );
            if c_min <= 1e-12 * c_scale {
                let mut v = SVector::<f64, 6>::zeros();
                for (a, g) in group.iter().enumerate() {
                    v += g * damped.eigenvectors[(a, j)];
                }
                return Err(unstable(0.0, w2.sqrt(), &v));
            }
            k = end;
        }
        Ok(())
    }

    /// Outputs (m/s^2, channel order) from state and input.
    pub fn output(&self, q: &Vec12, u: &SVector<f64, 2>) -> SVector<f64, 4> {
        self.cy * q + self.dy * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_is_symmetric_and_matrices_match_equations() {
        let v = VehicleParams::default();
        let s = BogieSystem::new(&v).unwrap();
        assert_eq!(s.k, s.k.transpose());
        assert_eq!(s.c, s.c.transpose());
        // Eq. 7 row: 2k_b [2 z_b - z_w1 - z_w2].
        assert_eq!(s.k[(0, 0)], 4.0 * 0.616e6);
        assert_eq!(s.k[(0, 2)], -2.0 * 0.616e6);
        // Eq. 8 row: 2 k_b a_b [2 a_b theta - (z_w1 - z_w2)].
        assert!((s.k[(1, 1)] - 4.0 * 0.616e6 * 1.25 * 1.25).abs() < 1e-6);
        assert_eq!(s.k[(1, 3)], 2.0 * 0.616e6 * 1.25);
        // Eq. 10: 2k_s + 2k_H on z_r.
        assert_eq!(s.k[(4, 4)], 2.0 * 70e6 + 2.0 * 1500e6);
        assert_eq!(s.g[(2, 0)], 2.0 * 1500e6);
        assert_eq!(s.g[(4, 0)], -2.0 * 1500e6);
        assert_eq!(s.c[(4, 4)], 2.0 * 20e3);
    }

    #[test]
    fn constant_eta_lifts_vehicle_and_leaves_rails() {
        let s = BogieSystem::new(&VehicleParams::default()).unwrap();
        let eta = 0.004;
        let rhs = s.g * SVector::<f64, 2>::new(eta, eta);
        let p = s.k.lu().solve(&rhs).unwrap();
        for (i, expect) in [eta, 0.0, eta, eta, 0.0, 0.0].iter().enumerate() {
            assert!((p[i] - expect).abs() < 1e-12, "dof {i}: {}", p[i]);
        }
    }

    #[test]
    fn default_system_is_stable_with_expected_modes() {
        let s = BogieSystem::new(&VehicleParams::default()).unwrap();
        let eig = s.eigenvalues().unwrap();
        assert_eq!(eig.len(), 12);
        assert!(eig.iter().all(|l| l.re < 0.0));
        // Bogie bounce on the primary suspension: about sqrt(4 k_b / m_b) = 30.2 rad/s.
        let bounce = (4.0 * 0.616e6 / 2700.0f64).sqrt();
        assert!(
            eig.iter()
                .any(|l| (l.norm() - bounce).abs() < 0.05 * bounce),
            "{eig:?}"
        );
    }

    #[test]
    fn undamped_system_is_refused_naming_parameters() {
        let v = VehicleParams {
            suspension_damping_n_s_per_m: 0.0,
            rail_damping_n_s_per_m: 0.0,
            ..VehicleParams::default()
        };
        let e = BogieSystem::new(&v).unwrap_err();
        assert!(matches!(e, ModelError::Unstable { .. }), "{e}");
        assert!(e.to_string().contains("damping"), "{e}");
    }

    #[test]
    fn a_passive_system_is_stable_however_stiff_its_contact() {
        // The Schur form of the state matrix called these unstable (real parts up to +9e5 1/s):
        // a contact 100x stiffer than the defaults against a track 5x stiffer or 5x softer.
        for kh in [1.5e9, 7.5e9, 3e10, 1.5e11] {
            for kr in [1.4e7, 7e7, 3.5e8] {
                let v = VehicleParams {
                    contact_stiffness_n_per_m: kh,
                    rail_stiffness_n_per_m: kr,
                    ..VehicleParams::default()
                };
                if let Err(e) = BogieSystem::new(&v) {
                    panic!("k_H {kh:e}, k_r {kr:e}: {e}");
                }
            }
        }
    }

    #[test]
    fn a_mode_no_damper_reaches_is_refused() {
        // Without track damping the rails still move with the wheelsets through the contact,
        // and the primary dampers damp every mode.
        let v = VehicleParams {
            rail_damping_n_s_per_m: 0.0,
            ..VehicleParams::default()
        };
        assert!(BogieSystem::new(&v).is_ok());
        // Without primary damping the bogie's modes are reached through the wheelsets and
        // the track dampers: still damped.
        let v = VehicleParams {
            suspension_damping_n_s_per_m: 0.0,
            ..VehicleParams::default()
        };
        assert!(BogieSystem::new(&v).is_ok());
        // Neither: every mode undamped; the first named is the lowest, the bogie's.
        let v = VehicleParams {
            suspension_damping_n_s_per_m: 0.0,
            rail_damping_n_s_per_m: 0.0,
            ..VehicleParams::default()
        };
        match BogieSystem::new(&v).unwrap_err() {
            ModelError::Unstable { re, im, dof, .. } => {
                assert_eq!(re, 0.0);
                assert!(im > 10.0 && im < 40.0, "{im}");
                assert!(dof == "z_b" || dof == "theta_b", "{dof}");
            }
            e => panic!("{e}"),
        }
    }

    #[test]
    fn bad_parameter_is_named() {
        let v = VehicleParams {
            wheelset_mass_kg: f64::NAN,
            ..VehicleParams::default()
        };
        let e = BogieSystem::new(&v).unwrap_err().to_string();
        assert!(
            e.contains("vehicle.wheelset_mass_kg") && e.contains("NaN"),
            "{e}"
        );
    }

    #[test]
    fn outputs_are_accelerations() {
        let s = BogieSystem::new(&VehicleParams::default()).unwrap();
        let q = Vec12::from_fn(|i, _| (i as f64 * 0.37).sin() * 1e-3);
        let u = SVector::<f64, 2>::new(1e-3, -2e-3);
        let qdot = s.a * q + s.b * u;
        let y = s.output(&q, &u);
        let pdd = qdot.fixed_rows::<6>(6);
        assert!((y[0] - pdd[2]).abs() < 1e-9 * pdd[2].abs().max(1.0));
        assert!((y[3] - (pdd[0] - s.a_b * pdd[1])).abs() < 1e-9);
    }
}
