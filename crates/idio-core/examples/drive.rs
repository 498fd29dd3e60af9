//! Driving a controller from a scripted sensor stream: how a Rust robot embeds idio-core.
//!
//! cargo run -p idio-core --example drive -- [SYSTEM] [PARATOPE] [SEED]
//!
//! The script is a robot that drives across open space, nears a wall on its left, gets
//! stuck against it, backs out and spots a door marker. Each line is one control
//! iteration: presenting antigens, dominant, alpha, executed antibody, the command, and
//! the RL score applied to the previous action.

use idio_core::{
    ANTIBODIES, Controller, ControllerConfig, Error, LaserSummary, MarkerObservation, Paratope, SensorSummary, System,
};

fn scan(z_min: f64, z_min_deg: f64, z_av: f64) -> LaserSummary {
    LaserSummary { z_min, z_min_bearing: z_min_deg.to_radians(), z_av, z_max: 8.0, z_max_bearing: 0.0 }
}

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let system: System = args.first().map_or("ID", String::as_str).parse()?;
    let paratope = Paratope::from_name_or_path(args.get(1).map_or("D1", String::as_str))?;
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut controller = Controller::new(ControllerConfig::new(system, paratope), seed)?;

    // (laser, rear sonar mean, distance travelled, marker)
    let script: Vec<(LaserSummary, f64, f64, Option<MarkerObservation>)> = vec![
        (scan(2.5, 0.0, 3.0), 2.0, 0.0, None),
        (scan(1.8, 40.0, 2.6), 2.0, 0.5, None),
        (scan(0.9, 50.0, 1.9), 2.0, 0.5, None),
        (scan(0.45, 60.0, 1.2), 2.0, 0.4, None),
        (scan(0.30, 20.0, 0.40), 1.5, 0.0, None),
        (scan(0.30, 20.0, 0.40), 0.3, 0.0, None),
        (scan(0.50, 15.0, 0.60), 1.0, 0.08, None),
        (scan(0.90, -30.0, 1.4), 1.2, 0.3, None),
        (scan(1.5, -60.0, 2.2), 1.5, 0.5, Some(MarkerObservation { bearing: 0.3, width: 0.05, range: 4.0 })),
        (scan(1.6, -70.0, 2.4), 1.5, 0.5, Some(MarkerObservation { bearing: 0.15, width: 0.08, range: 3.0 })),
    ];
    let mut summary = SensorSummary {
        laser: script[0].0,
        e_av: 0.0,
        distance_travelled: 0.0,
        forward_displacement: 0.0,
        markers: Vec::new(),
        doors_passed: 0,
        position: [0.0, 0.0],
    };
    println!("system {system}, paratope {}, seed {seed}", controller.paratope().name());
    for (k, (laser, e_av, dist, marker)) in script.into_iter().enumerate() {
        summary.laser = laser;
        summary.e_av = e_av;
        summary.distance_travelled = dist;
        summary.forward_displacement = dist;
        summary.markers.clear();
        summary.markers.extend(marker);
        let (command, record) = controller.step(&summary)?;
        let antigens: Vec<String> = record.presenting.iter().map(|a| a.to_string()).collect();
        let rl = record.rl.map_or("-".to_string(), |o| format!("{:+.4} to P[{}, {}]", o.tau, o.antibody, o.antigen));
        println!(
            "{k:2}: antigens {{{}}} dominant {} alpha {:2} executed {:2} {:<15} v {:+.2} m/s w {:+6.1} deg/s{} RL {rl}",
            antigens.join(","),
            record.dominant,
            record.alpha,
            record.executed,
            ANTIBODIES[record.executed as usize].name,
            command.linear,
            command.angular.to_degrees(),
            if record.differs { " (not alpha)" } else { "" },
        );
    }
    Ok(())
}
