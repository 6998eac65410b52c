use gaitmap_common::gaits::ReferenceGait;
use gaitmap_common::sim::*;
fn main() {
    let mut s = SimSettings::default();
    let args: Vec<String> = std::env::args().collect();
    if args.len() > 1 { s.solver_iterations = args[1].parse().unwrap(); }
    if args.len() > 2 { s.pgs_iterations = args[2].parse().unwrap(); }
    if args.len() > 3 { s.length_unit = args[3].parse().unwrap(); }
    let sim = Simulator::new(s).unwrap();
    let g = ReferenceGait::Tripod.genome();
    let t = std::time::Instant::now();
    let mut zs = vec![]; let mut ys = vec![]; let mut yaw=0.0;
    let e = sim.evaluate_traced(&g, Mode::Damaged{failed:[false;6]}, |r| { zs.push(r.position[2]); ys.push(r.position[1]); yaw=r.orientation[2]; });
    println!("{:?} speed {:.4} wall {:.3}s", e, e.performance/5.0, t.elapsed().as_secs_f64());
    let zmin = zs.iter().cloned().fold(1.0, f64::min); let zmax = zs.iter().cloned().fold(0.0, f64::max);
    println!("z [{zmin:.4},{zmax:.4}] y_end {:.4} yaw_end {:.3}", ys.last().unwrap(), yaw);
    let e = sim.evaluate(&g, Mode::MapBuilding);
    println!("map mode: {:?}", e);
}
