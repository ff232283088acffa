//! One design point through the library API: the paper's vehicle and fins at 6 Hz,
//! d_cg = 0.15 m, n_s = 4. Run with `cargo run --example design_point`.

use bauv::analysis::DesignSpec;
use bauv::control::lqr::LqrController;
use bauv::sim::HybridPlant;
use bauv::sim::step::StepSpec;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = DesignSpec {
        freq: 6.0,
        d_cg: 0.15,
        n_s: 4,
        ..DesignSpec::default()
    };
    let point = spec.analyze()?;
    let m = &point.model;
    println!("T* = {:.4} s", m.period);
    println!("A_d = {:.6}", m.A_d);
    println!("B_d = {:.6}", m.B_d.transpose());
    println!("d   = {:.6}", m.d.transpose());
    for z in &point.transfer.zeros {
        println!("zero {:.4}{:+.4}i  |z| = {:.4}", z.re, z.im, z.norm());
    }
    println!("minimum phase: {}", point.transfer.is_minimum_phase());
    let design = point.lqr.as_ref().map_err(|e| e.to_string())?;
    println!("K = {:.6}", design.gain);
    println!("Riccati residual = {:.2e}", design.riccati_residual);

    // Close the loop on the continuous plant for a 15° set point, over 20 s.
    let step = StepSpec {
        horizon: 20.0,
        points_per_period: 50,
        ..StepSpec::default()
    };
    let plant = HybridPlant::new(
        &spec.plant()?,
        &spec.fins,
        spec.operating_point(),
        step.points_per_period,
    )?;
    let (figures, _response) =
        step.run(&plant, &mut LqrController::new(design, step.setpoint()))?;
    println!(
        "settling (±2%): {}, max |β| = {:.3}°, wrong-way swing = {:.3}°",
        figures
            .settling_time
            .map_or("not settled within the run".to_string(), |t| format!(
                "{t:.3} s"
            )),
        figures.max_abs_bias_deg,
        figures.wrong_way_deg
    );
    Ok(())
}
