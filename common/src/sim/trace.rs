//! Per-step CSV traces of an evaluation, for plotting a run: base pose, joint angles and
//! targets, and foot contacts.

use super::StepRecord;
use crate::hexapod::robot::{JointKind, LEG_COUNT};
use std::io::{self, Write};

/// Writes the CSV header of a trace.
pub fn write_header(mut out: impl Write) -> io::Result<()> {
    write!(out, "step,time_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad")?;
    for prefix in ["q", "target"] {
        for leg in 1..=LEG_COUNT {
            for kind in JointKind::ALL {
                write!(out, ",{prefix}_{kind}_{leg}_rad")?;
            }
        }
    }
    for leg in 1..=LEG_COUNT {
        write!(out, ",foot_{leg}")?;
    }
    writeln!(out)
}

/// Writes one row of a trace.
pub fn write_row(mut out: impl Write, r: &StepRecord) -> io::Result<()> {
    write!(out, "{},{:.6}", r.step, r.time)?;
    for v in r.position.iter().chain(&r.orientation) {
        write!(out, ",{v:.6}")?;
    }
    for angles in [&r.joints, &r.targets] {
        for q in angles.iter().flatten() {
            write!(out, ",{q:.6}")?;
        }
    }
    for &foot in &r.feet {
        write!(out, ",{}", foot as u8)?;
    }
    writeln!(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_have_as_many_fields_as_the_header() {
        let mut header = Vec::new();
        write_header(&mut header).unwrap();
        let record = StepRecord {
            step: 3,
            time: 0.0125,
            position: [0.1, 0.0, 0.14],
            orientation: [0.0, 0.0, 0.5],
            joints: [[0.1; 3]; LEG_COUNT],
            targets: [[0.2; 3]; LEG_COUNT],
            feet: [true, false, true, false, true, false],
            links: Vec::new(),
        };
        let mut row = Vec::new();
        write_row(&mut row, &record).unwrap();
        let (header, row) = (
            String::from_utf8(header).unwrap(),
            String::from_utf8(row).unwrap(),
        );
        assert_eq!(header.split(',').count(), 8 + 36 + 6);
        assert_eq!(header.split(',').count(), row.split(',').count());
        assert!(row.starts_with("3,0.012500,0.100000,0.000000,0.140000"));
        assert!(row.trim_end().ends_with(",1,0,1,0,1,0"));
    }
}
