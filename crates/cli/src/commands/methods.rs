//! `bodymark methods`: list methods, landmark sets and landmarks.

use super::Global;
use bodymark_data::catalog;

/// Arguments of `bodymark methods`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Also list every landmark with its definition (and, where the built-in `phds` detector
    /// refines its prediction by that definition, the rule it applies).
    #[arg(long)]
    pub landmarks: bool,
    /// Also list every measurement of `bodymark measure`: unit, standard, how it is taken and
    /// its allowable error (Markdown table with --markdown).
    #[arg(long)]
    pub measurements: bool,
    /// Print the measurement list as the Markdown table of docs/measurements.md.
    #[arg(long, requires = "measurements")]
    pub markdown: bool,
}

/// Run `bodymark methods`.
pub fn run(args: Args, _g: &Global) -> anyhow::Result<()> {
    if args.markdown {
        // only the table (docs/measurements.md)
        return measurement_table(true);
    }
    outln!("methods:");
    for m in bodymark_api::methods() {
        outln!("  {:<14} {} ({})", m.name, m.summary, m.kind);
    }
    outln!("landmark sets:");
    for s in catalog::SET_NAMES {
        let n = catalog::landmark_set(s)?.len();
        outln!("  {s:<8} {n} landmarks");
    }
    if args.landmarks {
        outln!("landmarks:");
        for d in &catalog::LANDMARKS {
            outln!("  {:<16} {}", d.name, d.definition);
            if let Some(r) = d.refinement {
                outln!("  {:<16} phds refinement: {r}", "");
            }
        }
    }
    if args.measurements {
        measurement_table(false)?;
    }
    Ok(())
}

/// The measurement catalog, as text or as the Markdown table of docs/measurements.md.
fn measurement_table(markdown: bool) -> anyhow::Result<()> {
    use bodymark_data::measurements::{Tolerance, MEASUREMENTS};
    let tol = |t: Tolerance, unit: &str| match t {
        Tolerance::Absolute(a) => format!("{a} {unit}"),
        Tolerance::Relative(r) => format!("{}%", 100.0 * r),
    };
    if markdown {
        outln!("| Measurement | Unit | Standard | How bodymark takes it | Landmarks | Allowable error |");
        outln!("|---|---|---|---|---|---|");
        for m in MEASUREMENTS {
            outln!(
                "| `{}` | {} | {} | {} | {} | {} ({}) |",
                m.name,
                m.unit,
                m.standard,
                m.method,
                m.landmarks.join(", "),
                tol(m.tolerance, m.unit),
                m.tolerance_source
            );
        }
    } else {
        outln!("measurements:");
        for m in MEASUREMENTS {
            outln!(
                "  {:<20} {:<3} {} — {}",
                m.name,
                m.unit,
                m.standard,
                m.method
            );
            outln!(
                "  {:<20}     allowable error {}",
                "",
                tol(m.tolerance, m.unit)
            );
        }
    }
    Ok(())
}
