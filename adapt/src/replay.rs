//! `--replay FILE`: one self-contained HTML page that replays a simulated walk in 3-D. The page
//! draws every link as its shape (the hull of the paper robot's mesh, which map building
//! collides) or, toggled, as the collision shapes that carry the forces, posed from the
//! simulation's own per-step transforms (nothing is recomputed in the browser), with the
//! ground, the body's path, feet in contact highlighted and failed legs greyed; it needs no
//! network.

use anyhow::{Context, Result};
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::sim::{Evaluation, Mode, Part, Simulator, StepRecord};
use gaitmap_common::util::files::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// The page; the recorded walk replaces its data placeholder.
const PAGE: &str = include_str!("replay.html");
const PLACEHOLDER: &str = "/*REPLAY_DATA*/null";

/// Collects the steps of one evaluation as the page's JSON.
#[derive(Default)]
pub struct Recorder {
    frames: String,
    feet: String,
    steps: usize,
}

/// A number as the page reads it: 4 decimals (0.1 mm, 1e-4 of a quaternion), no trailing zeros.
fn short(out: &mut String, v: f32) {
    let text = format!("{v:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    out.push_str(if text == "-0" { "0" } else { text });
}

impl Recorder {
    /// Adds one physics step.
    pub fn record(&mut self, r: &StepRecord) {
        if self.steps > 0 {
            self.frames.push(',');
            self.feet.push(',');
        }
        self.frames.push('[');
        for (i, v) in r.links.iter().flatten().enumerate() {
            if i > 0 {
                self.frames.push(',');
            }
            short(&mut self.frames, *v);
        }
        self.frames.push(']');
        let feet: String = r.feet.iter().map(|&f| if f { '1' } else { '0' }).collect();
        let _ = write!(self.feet, "\"{feet}\"");
        self.steps += 1;
    }

    /// Writes the page for the walk recorded, titled `title`, of a robot with `failed` legs.
    pub fn write(
        self,
        path: &Path,
        sim: &Simulator,
        title: &str,
        failed: FailedLegs,
        evaluation: &Evaluation,
    ) -> Result<()> {
        let (parts, shapes) = sim.link_shapes();
        let links: Vec<serde_json::Value> = parts
            .iter()
            .map(|part| {
                let (leg, link) = match part {
                    Part::Leg { leg, link } => (*leg, link.name()),
                    _ => (0, "body"),
                };
                serde_json::json!({
                    "name": part.describe(),
                    "leg": leg,
                    "link": link,
                    "failed": leg > 0 && failed.0[leg - 1],
                })
            })
            .collect();
        let shapes: Vec<serde_json::Value> = shapes
            .iter()
            .map(|s| {
                serde_json::json!({"link": s.link, "kind": s.kind, "size": s.size, "pose": s.pose})
            })
            .collect();
        // Each link's hull as `{"vertices":[x,y,z,...],"triangles":[[a,b,c],...]}`.
        let mut hulls = String::new();
        for (i, (vertices, triangles)) in sim.link_hulls().iter().enumerate() {
            hulls.push_str(if i > 0 {
                ",{\"vertices\":["
            } else {
                "{\"vertices\":["
            });
            for (j, v) in vertices.iter().flatten().enumerate() {
                if j > 0 {
                    hulls.push(',');
                }
                short(&mut hulls, *v);
            }
            let _ = write!(hulls, "],\"triangles\":{}}}", serde_json::json!(triangles));
        }
        let duration = sim.settings.duration;
        let summary = serde_json::json!({
            "title": title,
            "failed_legs": failed.legs(),
            "speed_m_per_s": evaluation.performance / duration,
            "performance_m": evaluation.performance,
            "duty_factors": evaluation.descriptor,
            "termination": evaluation.termination.to_string(),
        });
        let data = format!(
            "{{\"dt\":{},\"summary\":{summary},\"links\":{},\"shapes\":{},\"hulls\":[{}],\"feet\":[{}],\"frames\":[{}]}}",
            sim.settings.dt,
            serde_json::Value::from(links),
            serde_json::Value::from(shapes),
            hulls,
            self.feet,
            self.frames
        );
        let page = PAGE.replace(PLACEHOLDER, &data);
        write_atomic(path, page.as_bytes())
            .with_context(|| format!("cannot write the replay {}", path.display()))
    }
}

/// Simulates `genome` once more with every step recorded and writes its replay to `path`.
pub fn write_replay(
    path: &Path,
    sim: &Simulator,
    genome: &Genome,
    failed: FailedLegs,
    title: &str,
) -> Result<Evaluation> {
    let mode = Mode::with_failed(failed);
    let mut recorder = Recorder::default();
    let evaluation = sim.evaluate_traced(genome, mode, |r| recorder.record(r));
    recorder.write(path, sim, title, failed, &evaluation)?;
    Ok(evaluation)
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn numbers_are_short_and_never_negative_zero() {
        let mut out = String::new();
        for v in [0.14f32, -0.00001, 1.0, -0.25, 0.123456] {
            short(&mut out, v);
            out.push(' ');
        }
        assert_eq!(out, "0.14 0 1 -0.25 0.1235 ");
    }
}
