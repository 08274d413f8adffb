//! Synthetic sine drive-signal specs, written by the daemon tests and the scenario suite
//! into temp files for the daemon to read (the scenario suite includes this file with
//! `#[path]`: each of the two test binaries has its own copy of this module).

/// One sine component of a synthetic spec.
#[derive(Debug, Clone, Copy)]
pub enum Sine {
    /// Heave, amplitude m.
    Heave { amplitude_m: f64, frequency_hz: f64 },
    /// Roll, amplitude degrees.
    // Built by the scenario suite only (it includes this file too); the daemon tests heave.
    #[allow(dead_code)]
    Roll {
        amplitude_deg: f64,
        frequency_hz: f64,
    },
}

/// A 500 Hz synthetic spec: the sum of `sines` for `duration_s`, faded in and out over
/// `fade_s`, about the platform point 1 m above the platform frame.
pub fn sine_spec(duration_s: f64, fade_s: f64, sines: &[Sine]) -> String {
    let mut parts = Vec::new();
    let mut components = String::new();
    for s in sines {
        let (dof, amplitude, frequency_hz) = match *s {
            Sine::Heave {
                amplitude_m,
                frequency_hz,
            } => {
                parts.push(format!(
                    "heave {} mm at {frequency_hz} Hz",
                    amplitude_m * 1e3
                ));
                (
                    "heave",
                    format!("amplitude_m = {amplitude_m:?}"),
                    frequency_hz,
                )
            }
            Sine::Roll {
                amplitude_deg,
                frequency_hz,
            } => {
                parts.push(format!("roll {amplitude_deg} deg at {frequency_hz} Hz"));
                (
                    "roll",
                    format!("amplitude_deg = {amplitude_deg:?}"),
                    frequency_hz,
                )
            }
        };
        components.push_str(&format!(
            "\n[[source.components]]\nkind = \"sine\"\ndof = \"{dof}\"\n{amplitude}\nfrequency_hz = {frequency_hz:?}\n"
        ));
    }
    format!(
        r#"description = "Test sines: {}, {duration_s} s with {fade_s} s fades"
rate_hz = 500
control_point_in_platform_m = [0.0, 0.0, 1.0]

[source]
kind = "synthetic"
duration_s = {duration_s:?}
{components}
[[steps]]
kind = "fade"
fade_in_s = {fade_s:?}
fade_out_s = {fade_s:?}
"#,
        parts.join(" + ")
    )
}
