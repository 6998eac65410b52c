//! The manual evaluator: a person next to the real robot. For every trial it shows the gait to
//! run (niche, parameters in physical units, and a JSON line for the robot's firmware), then
//! asks for the distance walked. It accepts a number in metres, `r` to show the gait again for a
//! re-run, `s` to skip a gait that cannot be run (recorded as 0 m) and `q` to stop for now; any
//! other answer is refused with a message and asked again. It is a trial runner of the M-BOA
//! driver, like the simulator.

use gaitmap_common::hexapod::controller::GaitController;
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::hexapod::robot::RobotModel;
use gaitmap_common::mboa::driver::{Measurement, TrialRunner, TrialView};
use std::io::{BufRead, Write};

/// Longest believable walk in one trial, metres (a guard against typing centimetres).
const MAX_DISTANCE_M: f64 = 20.0;

/// Talks to the operator through `input` and `out`.
pub struct Operator<R, W> {
    input: R,
    out: W,
    failed: FailedLegs,
    duration: f64,
    controller: Option<GaitController>,
}

impl<R: BufRead, W: Write> Operator<R, W> {
    /// An operator for a robot with `failed` legs and trials of `duration` seconds.
    pub fn new(input: R, out: W, failed: FailedLegs, duration: f64) -> Self {
        Operator {
            input,
            out,
            failed,
            duration,
            controller: RobotModel::embedded().ok().map(|m| GaitController::new(&m)),
        }
    }

    fn show(&mut self, t: &TrialView) -> std::io::Result<()> {
        let out = &mut self.out;
        writeln!(out)?;
        writeln!(
            out,
            "trial {} (at most {}): niche {}; the map says {:.3} m, M-BOA predicts {:.3} m",
            t.number, t.limit, t.niche, t.map_performance, t.predicted
        )?;
        let genome = match Genome::new(t.genome) {
            Ok(g) => g,
            Err(e) => {
                writeln!(
                    out,
                    "  this elite's genome is invalid ({e}): skip it with s"
                )?;
                return Ok(());
            }
        };
        let p = genome.decode();
        writeln!(out, "  body height {:.3} m, body speed {:.3} m/s", p.h, p.v)?;
        writeln!(out, "  leg  radius m  angle deg  step m  phase  duty")?;
        for (i, leg) in p.legs.iter().enumerate() {
            let state = if self.failed.0[i] {
                "  (failed: keep it locked)"
            } else {
                ""
            };
            writeln!(
                out,
                "  {:<4} {:>8.3} {:>10.1} {:>7.3} {:>6.2} {:>5.2}{state}",
                i + 1,
                leg.r,
                leg.theta.to_degrees(),
                leg.s,
                leg.phi,
                leg.beta
            )?;
        }
        if let Some(Err(why)) = self.controller.as_ref().map(|c| c.build(&genome)) {
            writeln!(
                out,
                "  warning: the controller cannot run this gait ({why}): skip it with s"
            )?;
        }
        let firmware = serde_json::json!({
            "niche": t.niche,
            "genome": t.genome,
            "body_height_m": p.h,
            "body_speed_m_per_s": p.v,
            "legs": p.legs.iter().enumerate().map(|(i, l)| serde_json::json!({
                "leg": i + 1,
                "radius_m": l.r,
                "angle_rad": l.theta,
                "step_height_m": l.s,
                "phase": l.phi,
                "duty_factor": l.beta,
            })).collect::<Vec<_>>(),
        });
        writeln!(out, "  firmware JSON: {firmware}")?;
        Ok(())
    }
}

impl<R: BufRead, W: Write> TrialRunner for Operator<R, W> {
    fn run(&mut self, trial: &TrialView) -> std::io::Result<Measurement> {
        self.show(trial)?;
        loop {
            write!(
                self.out,
                "distance walked in {} s, in metres (r = run it again, s = skip, q = quit): ",
                self.duration
            )?;
            self.out.flush()?;
            let mut line = String::new();
            if self.input.read_line(&mut line)? == 0 {
                writeln!(self.out)?;
                return Ok(Measurement::Quit);
            }
            match line.trim() {
                "q" | "quit" => return Ok(Measurement::Quit),
                "s" | "skip" => return Ok(Measurement::Skipped),
                "r" | "rerun" | "re-run" => {
                    writeln!(self.out, "run it again, then type the distance:")?;
                    self.show(trial)?;
                }
                text => match text.parse::<f64>() {
                    Ok(d) if d.is_finite() && d.abs() <= MAX_DISTANCE_M => {
                        writeln!(
                            self.out,
                            "recorded {d} m ({:.4} m/s)",
                            d / self.duration
                        )?;
                        return Ok(Measurement::Distance(d));
                    }
                    Ok(d) if d.is_finite() => writeln!(
                        self.out,
                        "{d} m is more than {MAX_DISTANCE_M} m in one trial: type metres, e.g. 0.42"
                    )?,
                    _ => writeln!(
                        self.out,
                        "{text:?} is not a distance: type metres like 0.42 (negative if it walked backwards), or r, s, q"
                    )?,
                },
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(genome: &[f64]) -> TrialView<'_> {
        TrialView {
            number: 2,
            limit: 41,
            niche: 17,
            genome,
            map_performance: 0.8,
            predicted: 0.7,
        }
    }

    fn answer(input: &str) -> (Measurement, String) {
        let genome = gaitmap_common::hexapod::gaits::ReferenceGait::Tripod
            .genome()
            .0;
        let mut out = Vec::new();
        let m = Operator::new(input.as_bytes(), &mut out, FailedLegs::of(&[2]), 5.0)
            .run(&view(&genome))
            .unwrap();
        (m, String::from_utf8(out).unwrap())
    }

    #[test]
    fn numbers_skips_quits_and_refusals() {
        let (m, out) = answer("abc\n1e9\n r \n0.42\n");
        assert!(matches!(m, Measurement::Distance(d) if d == 0.42));
        assert!(out.contains("\"abc\" is not a distance"), "{out}");
        assert!(out.contains("more than 20 m"), "{out}");
        assert_eq!(
            out.matches("trial 2 (at most 41): niche 17").count(),
            2,
            "r shows it again"
        );
        assert!(out.contains("(failed: keep it locked)"));
        assert!(out.contains("firmware JSON: {"));
        assert!(matches!(answer("s\n").0, Measurement::Skipped));
        assert!(matches!(answer("q\n").0, Measurement::Quit));
        assert!(
            matches!(answer("").0, Measurement::Quit),
            "end of input quits"
        );
    }
}
