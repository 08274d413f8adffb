//! Test fixtures: the reference rig and the worked examples of the kinematics notes.

use super::Hexapod;
use crate::config::RigConfig;

/// The reference rig of the kinematics notes (section 6), loaded from the lab config.
pub fn reference() -> Hexapod {
    let text = include_str!("../../rig-configs/lab-hexapod.toml");
    let cfg = RigConfig::from_toml_str("lab-hexapod.toml", text).unwrap();
    Hexapod::from_config(&cfg)
}

/// Section 9 of the kinematics notes: pose in file units and legs to 1e-6 m.
pub const EXAMPLES: [([f64; 6], [f64; 6]); 8] = [
    ([0.0; 6], [1.700000; 6]),
    (
        [0.0, 0.0, 0.0, 10.0, 0.0, 0.0],
        [1.573811, 1.820765, 1.864903, 1.736901, 1.668020, 1.550814],
    ),
    ([0.0, 0.0, 0.1, 0.0, 0.0, 0.0], [1.780639; 6]),
    (
        [0.0, 0.0, 0.0, 0.0, 0.0, 15.0],
        [1.533424, 1.905014, 1.533424, 1.905014, 1.533424, 1.905014],
    ),
    (
        [0.0, 0.0, 0.0, 0.0, 10.0, 0.0],
        [1.597263, 1.597263, 1.645890, 1.864626, 1.864626, 1.645890],
    ),
    (
        [0.0, 0.2, 0.0, 0.0, 0.0, 0.0],
        [1.631674, 1.788194, 1.671260, 1.589173, 1.826069, 1.751254],
    ),
    (
        [0.05, -0.03, 0.08, 5.0, -3.0, 4.0],
        [1.675365, 1.878220, 1.845845, 1.797388, 1.627469, 1.780011],
    ),
    (
        [0.0, 0.0, 0.2, 15.0, 0.0, 0.0],
        [1.663677, 2.049864, 2.122358, 1.921822, 1.814434, 1.633724],
    ),
];
