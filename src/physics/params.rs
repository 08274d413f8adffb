//! Physical parameters of the pendulum boom suspension, named by function.
//!
//! The two sets of the source paper (Cui et al. 2018) are available by name: Table 1
//! ([`SuspensionParams::initial`]) and Table 4 ([`SuspensionParams::optimum`]). Paper K1/C1 are
//! the lateral absorber (`k_lat`/`c_lat`, acting on roll) and K2/C2 the vertical absorber
//! (`k_vert`/`c_vert`, acting along the rod), following the paper's Table 1; see
//! suspension-model.md section 3.1 for why. The attachment geometry (`h_a_m`, `w_a_m`) is an
//! assumption the paper does not give, configurable in the rig config.

use crate::config::{SuspensionConfig, SuspensionParameterSet};

use super::PhysicsError;

/// Standard gravity used by the model, m/s² (a fixed value, as in the reference figures).
pub const G_M_PER_S2: f64 = 9.81;

/// Assumed depth below the pivot O of the lateral-absorber line at equilibrium, m.
pub const DEFAULT_H_A_M: f64 = 1.5;

/// Assumed installed (= free) length of the lateral absorber, m.
pub const DEFAULT_W_A_M: f64 = 0.5;

/// Parameters of the planar 2-DOF pendulum suspension model (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SuspensionParams {
    /// Mass of boom + centre frame, kg (paper m).
    pub mass_kg: f64,
    /// Roll inertia of boom + centre frame about its mass centre P, kg·m² (paper I).
    pub inertia_kg_m2: f64,
    /// Distance from the pivot O to P along the rod at static equilibrium, m (paper l).
    pub s0_m: f64,
    /// Lateral absorber stiffness (paper K1), N/m.
    pub k_lat: f64,
    /// Lateral absorber damping (paper C1), N·s/m.
    pub c_lat: f64,
    /// Vertical absorber stiffness, acting along the rod (paper K2), N/m.
    pub k_vert: f64,
    /// Vertical absorber damping, acting along the rod (paper C2), N·s/m.
    pub c_vert: f64,
    /// Depth below O of the lateral-absorber line and of its centre-frame end A, m.
    pub h_a_m: f64,
    /// Installed length of the lateral absorber (its free length, no preload), m.
    pub w_a_m: f64,
    /// Gravitational acceleration, m/s².
    pub g_m_per_s2: f64,
}

impl SuspensionParams {
    /// Paper Table 1 ("initial" parameters) with the assumed geometry h_A = 1.5 m,
    /// w_A = 0.5 m.
    pub const fn initial() -> Self {
        Self {
            mass_kg: 922.6,
            inertia_kg_m2: 32_700.0,
            s0_m: 1.1,
            k_lat: 25_760.0,
            c_lat: 11_389.7,
            k_vert: 13_350.0,
            c_vert: 5_110.0,
            h_a_m: DEFAULT_H_A_M,
            w_a_m: DEFAULT_W_A_M,
            g_m_per_s2: G_M_PER_S2,
        }
    }

    /// Paper Table 4 (optimum) with the assumed geometry h_A = 1.5 m, w_A = 0.5 m.
    pub const fn optimum() -> Self {
        Self {
            k_lat: 21_167.0,
            c_lat: 14_069.0,
            k_vert: 10_306.0,
            c_vert: 5_882.0,
            ..Self::initial()
        }
    }

    /// The named paper set with the assumed geometry.
    pub const fn for_set(set: SuspensionParameterSet) -> Self {
        match set {
            SuspensionParameterSet::Initial => Self::initial(),
            SuspensionParameterSet::Optimum => Self::optimum(),
        }
    }

    /// The paper set called `name` (`"initial"` or `"optimum"`), as for `--params NAME`.
    pub fn by_name(name: &str) -> Result<Self, PhysicsError> {
        SuspensionParameterSet::from_name(name)
            .map(Self::for_set)
            .ok_or_else(|| PhysicsError::UnknownParameterSet {
                name: name.to_string(),
            })
    }

    /// Parameters from a validated `[suspension]` config section: the named set, then the
    /// configured geometry, then the single-parameter overrides.
    pub fn from_config(config: &SuspensionConfig) -> Result<Self, PhysicsError> {
        let o = &config.overrides;
        let base = Self::for_set(config.parameters);
        let p = Self {
            mass_kg: o.mass_kg.unwrap_or(base.mass_kg),
            inertia_kg_m2: o.inertia_kg_m2.unwrap_or(base.inertia_kg_m2),
            s0_m: o.s0_m.unwrap_or(base.s0_m),
            k_lat: o.k_lat.unwrap_or(base.k_lat),
            c_lat: o.c_lat.unwrap_or(base.c_lat),
            k_vert: o.k_vert.unwrap_or(base.k_vert),
            c_vert: o.c_vert.unwrap_or(base.c_vert),
            h_a_m: config.h_a_m,
            w_a_m: config.w_a_m,
            g_m_per_s2: G_M_PER_S2,
        };
        p.validate()?;
        Ok(p)
    }

    /// As [`from_config`](Self::from_config), with the named set replaced by `set_name` when
    /// given (the CLI's `--params NAME`); the configured geometry and overrides still apply.
    pub fn from_config_with_set(
        config: &SuspensionConfig,
        set_name: Option<&str>,
    ) -> Result<Self, PhysicsError> {
        let mut config = *config;
        if let Some(name) = set_name {
            config.parameters = SuspensionParameterSet::from_name(name).ok_or_else(|| {
                PhysicsError::UnknownParameterSet {
                    name: name.to_string(),
                }
            })?;
        }
        Self::from_config(&config)
    }

    /// Checks that every parameter is finite and in its physical range (masses, lengths and
    /// stiffnesses positive, damping non-negative).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let positive = [
            ("mass_kg", self.mass_kg),
            ("inertia_kg_m2", self.inertia_kg_m2),
            ("s0_m", self.s0_m),
            ("k_lat", self.k_lat),
            ("k_vert", self.k_vert),
            ("h_a_m", self.h_a_m),
            ("w_a_m", self.w_a_m),
            ("g_m_per_s2", self.g_m_per_s2),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(PhysicsError::InvalidParameter {
                    name,
                    value,
                    reason: "must be a finite number greater than 0",
                });
            }
        }
        for (name, value) in [("c_lat", self.c_lat), ("c_vert", self.c_vert)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(PhysicsError::InvalidParameter {
                    name,
                    value,
                    reason: "must be a finite number of at least 0",
                });
            }
        }
        Ok(())
    }

    /// Roll inertia about the pivot at equilibrium, I + m s0², kg·m².
    pub fn pivot_inertia_kg_m2(&self) -> f64 {
        self.inertia_kg_m2 + self.mass_kg * self.s0_m * self.s0_m
    }

    /// Static deflection of the vertical absorber, m g / K_v, m (its preload over K_v).
    pub fn vertical_preload_deflection_m(&self) -> f64 {
        self.mass_kg * self.g_m_per_s2 / self.k_vert
    }

    /// Gravity roll stiffness of the bare pendulum, m g s0, N·m/rad.
    pub fn gravity_roll_stiffness_n_m_per_rad(&self) -> f64 {
        self.mass_kg * self.g_m_per_s2 * self.s0_m
    }

    /// The same parameters with both absorber dampers removed (for energy checks).
    pub fn without_damping(&self) -> Self {
        Self {
            c_lat: 0.0,
            c_vert: 0.0,
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SuspensionOverrides;

    fn config(set: SuspensionParameterSet) -> SuspensionConfig {
        SuspensionConfig {
            parameters: set,
            h_a_m: 1.4,
            w_a_m: 0.6,
            pivot_in_platform_m: [0.0, 0.0, 1.0],
            overrides: SuspensionOverrides::default(),
        }
    }

    #[test]
    fn paper_sets_hold_the_table_values() {
        let i = SuspensionParams::initial();
        assert_eq!(
            (i.k_lat, i.c_lat, i.k_vert, i.c_vert),
            (25_760.0, 11_389.7, 13_350.0, 5_110.0)
        );
        let o = SuspensionParams::optimum();
        assert_eq!(
            (o.k_lat, o.c_lat, o.k_vert, o.c_vert),
            (21_167.0, 14_069.0, 10_306.0, 5_882.0)
        );
        assert_eq!((o.mass_kg, o.inertia_kg_m2, o.s0_m), (922.6, 32_700.0, 1.1));
        assert!((i.pivot_inertia_kg_m2() - 33_816.346).abs() < 1e-9);
        assert!((i.gravity_roll_stiffness_n_m_per_rad() - 9_955.776_6).abs() < 1e-3);
        // Preload deflections quoted in section 3.3 (A1).
        assert!((i.vertical_preload_deflection_m() - 0.678).abs() < 5e-4);
        assert!((o.vertical_preload_deflection_m() - 0.878).abs() < 5e-4);
    }

    #[test]
    fn by_name_accepts_the_two_sets_only() {
        assert_eq!(
            SuspensionParams::by_name("optimum"),
            Ok(SuspensionParams::optimum())
        );
        assert_eq!(
            SuspensionParams::by_name("initial"),
            Ok(SuspensionParams::initial())
        );
        let e = SuspensionParams::by_name("best").unwrap_err();
        assert!(e.to_string().contains("`best`"), "{e}");
    }

    #[test]
    fn from_config_applies_set_then_geometry_then_overrides() {
        let mut c = config(SuspensionParameterSet::Optimum);
        c.overrides.c_vert = Some(6_000.0);
        c.overrides.mass_kg = Some(900.0);
        let p = SuspensionParams::from_config(&c).unwrap();
        assert_eq!(p.k_lat, 21_167.0);
        assert_eq!(p.c_vert, 6_000.0);
        assert_eq!(p.mass_kg, 900.0);
        assert_eq!((p.h_a_m, p.w_a_m), (1.4, 0.6));
        assert_eq!(p.g_m_per_s2, 9.81);
    }

    #[test]
    fn a_set_name_replaces_the_configured_set_but_keeps_overrides() {
        let mut c = config(SuspensionParameterSet::Initial);
        c.overrides.k_vert = Some(12_000.0);
        let p = SuspensionParams::from_config_with_set(&c, Some("optimum")).unwrap();
        assert_eq!((p.k_lat, p.k_vert, p.h_a_m), (21_167.0, 12_000.0, 1.4));
        let p = SuspensionParams::from_config_with_set(&c, None).unwrap();
        assert_eq!(p.k_lat, 25_760.0);
        assert!(matches!(
            SuspensionParams::from_config_with_set(&c, Some("x")),
            Err(PhysicsError::UnknownParameterSet { .. })
        ));
    }

    #[test]
    fn validate_names_the_bad_parameter() {
        let p = SuspensionParams {
            k_vert: -1.0,
            ..SuspensionParams::initial()
        };
        let e = p.validate().unwrap_err();
        assert!(e.to_string().contains("`k_vert` = -1"), "{e}");
        let p = SuspensionParams {
            c_lat: f64::NAN,
            ..SuspensionParams::initial()
        };
        assert!(matches!(
            p.validate(),
            Err(PhysicsError::InvalidParameter { name: "c_lat", .. })
        ));
        assert!(
            SuspensionParams::initial()
                .without_damping()
                .validate()
                .is_ok()
        );
    }
}
