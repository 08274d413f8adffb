//! The embedded pendulum boom-suspension model (suspension-model.md sections 1–9).
//!
//! A planar, two-degree-of-freedom model derived by Lagrange from exact kinematics: the rod,
//! centre frame and boom roll together about the pivot O on the support frame (θ, absolute,
//! positive left side up) while boom + centre frame slide along the rod (s, pivot to mass
//! centre). The lateral absorber (paper K1/C1) spans centre frame and support frame and
//! produces the only elastic roll moment; the vertical absorber (paper K2/C2) acts along the
//! rod. Base inputs: support-frame roll φ_v and pivot translation (y_v, z_v). Outputs: boom
//! roll θ (the IMU) and centre displacement u = s0 − s (the LVDT, positive up the rod).
//!
//! * [`params`]: [`SuspensionParams`] and the paper's two parameter sets;
//! * [`geometry`]: the lateral absorber's length and partial derivatives;
//! * [`model`]: momentum-form and acceleration-form right-hand sides, states, energy;
//! * [`integrate`]: RK4 steps;
//! * [`stepper`]: [`SuspensionModel`], the streaming real-time model (allocation-free);
//! * [`linear`]: linearised modes, analytic and from a numerical Jacobian;
//! * [`release`]: initial states and free responses after a release;
//! * [`response`]: extrema, period, decrement and settling of a free response;
//! * [`mount`]: pivot inputs from a platform pose whose reference point is not at O;
//! * [`simulate`]: offline runs over a mount-motion series;
//! * [`vehicle`]: the roll-plane sprayer vehicle model and its mount kinematics (§10.3–10.4),
//!   for synthetic tracks.
//!
//! SI units and radians throughout.

mod error;
pub mod geometry;
pub mod integrate;
pub mod linear;
pub mod model;
pub mod mount;
pub mod params;
pub mod release;
pub mod response;
pub mod simulate;
pub mod stepper;
pub mod vehicle;

pub use error::{PhysicsError, SeriesError};
pub use linear::{LinearModes, ModeProperties, jacobian_modes, linear_modes};
pub use model::{BoomState, MomentumState, MountAccelInput, MountInput, StateVector};
pub use mount::{PivotMotion, PivotOffset, PlatformRollPlaneMotion, pivot_motion};
pub use params::SuspensionParams;
pub use release::{FreeResponse, free_response, heave_release_state, roll_release_state};
pub use simulate::{MountSeries, SimulationRun, SimulationSummary, simulate_series};
pub use stepper::{BoomOutput, Interpolation, StepFault, SuspensionModel};
