//! Times `exact` and `fast` LIC of the two-charge grid and prints their RMSE:
//! `cargo run --release -p tetvis-flow --example lic_timing -- [N] [L in spacings] [kernel]`.

use tetvis_flow::lic::lic_rmse;
use tetvis_flow::{lic, Kernel, Length, LicInput, LicOptions, Method};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(64), |s| s.parse())?;
    let l: f64 = args.get(2).map_or(Ok(10.0), |s| s.parse())?;
    let kernel: Kernel = args.get(3).map_or(Ok(Kernel::Box), |s| s.parse())?;
    let methods: Vec<Method> = match args.get(4) {
        Some(m) => vec![m.parse()?],
        None => vec![Method::Fast, Method::Exact],
    };
    let grid = tetvis_flow::demo::two_charge_grid(n)?;
    let mut outs = Vec::new();
    for method in methods {
        let mut o = LicOptions::new("E");
        o.length = Length::Spacings(l);
        o.kernel = kernel;
        o.method = method;
        let (out, s) = lic(LicInput::Grid(&grid), &o)?;
        println!(
            "{n}^3 L={l}v {kernel} {method}: {:.3} s, {:.2} M points/s, {} streamlines, {} steps, mean hits {:.2}",
            s.seconds,
            s.points_per_second / 1e6,
            s.streamlines,
            s.steps,
            s.mean_hits
        );
        outs.push(out);
    }
    if outs.len() == 2 {
        println!(
            "RMSE fast vs exact: {:.4}",
            lic_rmse(&outs[0], &outs[1]).unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
