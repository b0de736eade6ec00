//! One module per subcommand. Each has an `Args` (clap) and a `run(args, &Global)`.

#[macro_use]
pub mod output;

pub mod align;
pub mod bench;
pub mod canonical;
pub mod compare;
pub mod convert;
pub mod cv;
pub mod describe;
pub mod detect;
pub mod eigen;
pub mod eval;
pub mod fit;
pub mod geodesic;
pub mod info;
pub mod measure;
pub mod methods;
pub mod render;
pub mod segment;
pub mod sequence;
pub mod synth;
pub mod train;
pub mod view;

/// Options every command takes.
#[derive(clap::Args, Debug, Clone)]
pub struct Global {
    /// Print only errors.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// More log output (-v: info, -vv: debug, -vvv: trace).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// Worker threads for parallel work (default: all cores).
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
}

impl Global {
    /// Set up logging to stderr and the thread pool.
    pub fn init_logging(&self) {
        let level = if self.quiet {
            log::LevelFilter::Error
        } else {
            match self.verbose {
                0 => log::LevelFilter::Warn,
                1 => log::LevelFilter::Info,
                2 => log::LevelFilter::Debug,
                _ => log::LevelFilter::Trace,
            }
        };
        env_logger::Builder::new()
            .filter_level(level)
            .format_timestamp(None)
            .format_target(false)
            .parse_env("BODYMARK_LOG")
            .init();
        if let Some(n) = self.threads {
            let _ = rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build_global();
        }
    }

    /// Whether progress bars should be drawn.
    #[allow(dead_code)]
    pub fn progress(&self) -> bool {
        !self.quiet
    }
}

pub use output::exit_code;
