//! The six degrees of freedom, their names in files and their units.

use std::fmt;

/// One degree of freedom of a pose, in pose order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dof {
    /// Forward translation, m.
    Surge,
    /// Leftward translation, m.
    Sway,
    /// Upward translation, m.
    Heave,
    /// Rotation about X (left side up), rad.
    Roll,
    /// Rotation about Y (nose down), rad.
    Pitch,
    /// Rotation about Z (nose left), rad.
    Yaw,
}

impl Dof {
    /// All DOF in pose order (surge, sway, heave, roll, pitch, yaw).
    pub const ALL: [Dof; 6] = [
        Dof::Surge,
        Dof::Sway,
        Dof::Heave,
        Dof::Roll,
        Dof::Pitch,
        Dof::Yaw,
    ];

    /// Position in pose order, 0..6.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The DOF's name in specs and column names, e.g. `roll`.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Surge => "surge",
            Dof::Sway => "sway",
            Dof::Heave => "heave",
            Dof::Roll => "roll",
            Dof::Pitch => "pitch",
            Dof::Yaw => "yaw",
        }
    }

    /// Parses a DOF name as written in specs and CSV headers.
    pub fn from_name(name: &str) -> Option<Dof> {
        Dof::ALL.into_iter().find(|d| d.name() == name)
    }

    /// True for roll, pitch and yaw.
    pub fn is_angular(self) -> bool {
        matches!(self, Dof::Roll | Dof::Pitch | Dof::Yaw)
    }

    /// The unit people see for this DOF: `deg` for angles, `m` for translations.
    pub fn file_unit(self) -> &'static str {
        if self.is_angular() { "deg" } else { "m" }
    }

    /// Factor from SI (m, rad) to file units (m, deg).
    pub fn si_to_file(self) -> f64 {
        if self.is_angular() {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        }
    }
}

impl fmt::Display for Dof {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of DOF a step or source applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DofSet(pub [bool; 6]);

impl DofSet {
    /// Every DOF.
    pub const ALL: DofSet = DofSet([true; 6]);

    /// No DOF.
    pub const NONE: DofSet = DofSet([false; 6]);

    /// The set holding the given DOF.
    pub fn of(dofs: &[Dof]) -> Self {
        let mut s = Self::NONE;
        for d in dofs {
            s.0[d.index()] = true;
        }
        s
    }

    /// True when `dof` is in the set.
    pub fn contains(self, dof: Dof) -> bool {
        self.0[dof.index()]
    }

    /// The DOF in the set, in pose order.
    pub fn iter(self) -> impl Iterator<Item = Dof> {
        Dof::ALL.into_iter().filter(move |d| self.contains(*d))
    }
}

/// Unit of a CSV column, from its name suffix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnUnit {
    /// `_deg`.
    Degree,
    /// `_rad`.
    Radian,
    /// `_m`.
    Metre,
    /// `_mm`.
    Millimetre,
}

impl ColumnUnit {
    /// Parses a unit suffix (without the underscore).
    pub fn from_suffix(s: &str) -> Option<Self> {
        match s {
            "deg" => Some(Self::Degree),
            "rad" => Some(Self::Radian),
            "m" => Some(Self::Metre),
            "mm" => Some(Self::Millimetre),
            _ => None,
        }
    }

    /// True for the angle units.
    pub fn is_angular(self) -> bool {
        matches!(self, Self::Degree | Self::Radian)
    }

    /// Factor converting a value in this unit to SI (m, rad).
    pub fn to_si(self) -> f64 {
        match self {
            Self::Degree => std::f64::consts::PI / 180.0,
            Self::Radian | Self::Metre => 1.0,
            Self::Millimetre => 1e-3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_in_pose_order() {
        for (i, d) in Dof::ALL.into_iter().enumerate() {
            assert_eq!(d.index(), i);
            assert_eq!(Dof::from_name(d.name()), Some(d));
        }
        assert_eq!(Dof::from_name("bounce"), None);
        assert!(Dof::Roll.is_angular() && !Dof::Heave.is_angular());
    }

    #[test]
    fn units_convert_to_si() {
        assert_eq!(ColumnUnit::from_suffix("mm").map(|u| u.to_si()), Some(1e-3));
        assert!((ColumnUnit::Degree.to_si() * 180.0 - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(ColumnUnit::from_suffix("km"), None);
    }
}
