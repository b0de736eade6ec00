//! What every command shares about output: writes to standard output that never panic, the
//! exit-code convention, error printing, and the per-output claim files of batch runs.
//!
//! Standard output follows ripgrep's convention: a closed pipe (`bodymark methods | head -1`)
//! ends the program quietly with exit status 0; any other write error (`> /dev/full`) is a
//! one-line error with exit status 1.

use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Print a line to standard output, returning from the enclosing function (which must return
/// `anyhow::Result`) when standard output is closed or full. Use instead of `println!`.
macro_rules! outln {
    () => {
        $crate::commands::output::stdout_write(format_args!("\n"))?
    };
    ($($arg:tt)*) => {
        $crate::commands::output::stdout_write(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// Print to standard output without a newline; see [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::commands::output::stdout_write(format_args!($($arg)*))?
    };
}

/// Standard output could not be written (closed pipe, full disk).
#[derive(Debug)]
pub struct StdoutError(pub std::io::Error);

impl fmt::Display for StdoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write to standard output: {}", self.0)
    }
}

impl std::error::Error for StdoutError {}

/// Write to the (locked) standard output.
///
/// # Errors
/// [`StdoutError`] when the write fails.
pub fn stdout_write(args: fmt::Arguments<'_>) -> Result<(), StdoutError> {
    std::io::stdout()
        .lock()
        .write_fmt(args)
        .map_err(StdoutError)
}

/// Flush standard output at the end of a command.
///
/// # Errors
/// [`StdoutError`] when the flush fails.
pub fn stdout_flush() -> Result<(), StdoutError> {
    std::io::stdout().lock().flush().map_err(StdoutError)
}

/// The work of a command failed (some meshes failed, detection failed): exit status 1.
#[derive(Debug)]
pub struct Failed(pub String);

impl fmt::Display for Failed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Failed {}

/// The exit-code convention, printed in the top-level `--help`.
pub const EXIT_CODES: &str = "Exit status (every command):\n  \
    0  success (also when standard output is a closed pipe, as in `bodymark methods | head -1`)\n  \
    1  the work failed: some meshes of a directory failed, detection or solving failed, an \
    output could not be written (disk full)\n  \
    2  bad input or usage: bad arguments, an unreadable or invalid file, an output that exists \
    without --force";

/// Whether the error is a closed standard output (ends the program quietly, status 0).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<StdoutError>()
            .is_some_and(|s| s.0.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn io_code(e: &std::io::Error) -> i32 {
    use std::io::ErrorKind as K;
    match e.kind() {
        K::StorageFull | K::WriteZero | K::OutOfMemory | K::BrokenPipe | K::Interrupted => 1,
        _ => 2,
    }
}

/// The status one cause decides, if it decides one.
fn classify(c: &(dyn std::error::Error + 'static)) -> Option<i32> {
    if c.is::<Failed>() || c.is::<StdoutError>() {
        return Some(1);
    }
    if let Some(e) = c.downcast_ref::<std::io::Error>() {
        return Some(io_code(e));
    }
    if let Some(e) = c.downcast_ref::<bodymark_mesh::Error>() {
        return Some(match e {
            bodymark_mesh::Error::Io { source, .. } => io_code(source),
            _ => 2,
        });
    }
    if let Some(e) = c.downcast_ref::<bodymark_data::Error>() {
        return Some(match e {
            bodymark_data::Error::Io { source, .. } => io_code(source),
            bodymark_data::Error::Mesh(m) => return classify(m),
            _ => 2,
        });
    }
    if let Some(e) = c.downcast_ref::<bodymark_landmark::Error>() {
        use bodymark_landmark::Error as E;
        return match e {
            E::Training(_) | E::Other(_) => Some(1),
            E::Data(d) => classify(d),
            E::Mesh(m) => classify(m),
            _ => Some(2),
        };
    }
    if let Some(e) = c.downcast_ref::<bodymark_spectral::Error>() {
        use bodymark_spectral::Error as E;
        return match e {
            E::Factorization { .. } | E::NotConverged { .. } => Some(1),
            E::Mesh(m) => classify(m),
            _ => Some(2),
        };
    }
    if let Some(e) = c.downcast_ref::<bodymark_segment::Error>() {
        use bodymark_segment::Error as E;
        return match e {
            E::Spectral { .. } | E::Training(_) => Some(1),
            E::Mesh(m) => classify(m),
            E::Data(d) => classify(d),
            _ => Some(2),
        };
    }
    if let Some(e) = c.downcast_ref::<bodymark_eval::Error>() {
        use bodymark_eval::Error as E;
        return match e {
            E::Io { source, .. } => Some(io_code(source)),
            E::Geometry { .. } | E::Plot { .. } => Some(1),
            E::Data(d) => classify(d),
            E::Mesh(m) => classify(m),
            E::Landmark(l) => classify(l),
            _ => Some(2),
        };
    }
    if let Some(e) = c.downcast_ref::<bodymark_render::Error>() {
        use bodymark_render::Error as E;
        return match e {
            E::Io { source, .. } => Some(io_code(source)),
            E::Png { .. } => Some(1),
            E::Mesh(m) => classify(m),
            _ => Some(2),
        };
    }
    if let Some(e) = c.downcast_ref::<bodymark_synth::Error>() {
        use bodymark_synth::Error as E;
        return match e {
            E::Io { source, .. } => Some(io_code(source)),
            E::Sample { .. } => Some(1),
            E::Data(d) => classify(d),
            E::Mesh(m) => classify(m),
            _ => Some(2),
        };
    }
    if c.is::<serde_json::Error>() {
        return Some(2);
    }
    None
}

/// Exit status for an error (see [`EXIT_CODES`]): the first cause of the chain with a known
/// type decides; the CLI's own messages (argument checks) are usage errors, 2.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    e.chain().find_map(classify).unwrap_or(2)
}

/// The stem of a mesh file for the outputs named after it: `scan.ply.gz` → `scan`, another
/// file `a.b` → `a`.
pub fn mesh_file_stem(path: &std::path::Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    bodymark_data::dataset::mesh_stem(&name)
        .map(|(s, _)| s)
        .unwrap_or_else(|| {
            name.rsplit_once('.')
                .map(|(s, _)| s.to_string())
                .unwrap_or(name.clone())
        })
}

/// The lines `main` prints for an error (see [`bodymark_api::error_lines`]), the first
/// prefixed by `error: `.
pub fn error_lines(e: &anyhow::Error) -> Vec<String> {
    let mut lines = bodymark_api::error_lines(e);
    lines[0] = format!("error: {}", lines[0]);
    lines
}

/// A per-output claim of a batch run: `.NAME.claim` beside the output, created exclusively
/// and holding the PID of the run doing that output, so that two runs into one directory
/// share the work. Removed when dropped.
#[derive(Debug)]
pub struct Claim {
    path: PathBuf,
}

/// What [`Claim::take`] found.
#[derive(Debug)]
pub enum ClaimState {
    /// This run owns the output now.
    Mine(Claim),
    /// A live run (this PID) is doing the output.
    Taken(u32),
}

impl Claim {
    /// The claim file of an output.
    pub fn path_for(output: &Path) -> PathBuf {
        let name = output
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        output.with_file_name(format!(".{name}.claim"))
    }

    /// Claim `output`: create its claim file exclusively, or take over the claim of a dead
    /// process.
    ///
    /// # Errors
    /// I/O errors creating the claim file, naming it.
    pub fn take(output: &Path) -> anyhow::Result<ClaimState> {
        let path = Self::path_for(output);
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let claim = Claim { path: path.clone() };
                    write!(f, "{}", std::process::id())
                        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
                    return Ok(ClaimState::Mine(claim));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    match claim_owner(&path) {
                        Some(pid) => return Ok(ClaimState::Taken(pid)),
                        None => {
                            log::info!("{}: stale claim, taken over", path.display());
                            let _ = std::fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => anyhow::bail!("{}: cannot create the claim file: {e}", path.display()),
            }
        }
        anyhow::bail!(
            "{}: cannot claim this output (the claim file keeps coming back)",
            path.display()
        )
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The live process holding a claim file, or `None` when the claim is stale (its process
/// is dead, or the file is gone). A claim being written (empty) counts as live for a minute.
pub fn claim_owner(claim: &Path) -> Option<u32> {
    let text = std::fs::read_to_string(claim).ok()?;
    match text.trim().parse::<u32>() {
        Ok(pid) if pid == std::process::id() => Some(pid),
        Ok(pid) => match bodymark_data::format::pid_alive(pid) {
            Some(false) => None,
            _ => Some(pid),
        },
        Err(_) => {
            let age = std::fs::metadata(claim)
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .map(|d| d.as_secs())
                .unwrap_or(0);
            (age < 60).then_some(0)
        }
    }
}

/// `1 mesh`, `2 meshes`: a count with the right form of the noun.
pub fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// End a directory run: list the meshes that failed on stderr (each error without its repeated
/// path prefix) and fail with [`Failed`] when there were any.
pub fn batch_result(failed: &[(std::path::PathBuf, String)], total: usize) -> anyhow::Result<()> {
    if failed.is_empty() {
        return Ok(());
    }
    eprintln!("{} failed:", plural(failed.len(), "mesh", "meshes"));
    for (p, e) in failed {
        let e = e.strip_prefix(&format!("{}: ", p.display())).unwrap_or(e);
        eprintln!("  {}: {e}", p.display());
    }
    Err(Failed(format!(
        "{} of {} failed (listed above)",
        failed.len(),
        plural(total, "mesh", "meshes")
    ))
    .into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_causes_are_printed_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file");
        let e = anyhow::Error::new(bodymark_data::Error::io("x.ply", io)).context("reading x.ply");
        let lines = error_lines(&e);
        assert_eq!(lines, ["error: reading x.ply", "  caused by: No such file"]);
        assert_eq!(exit_code(&e), 2);
        let f = anyhow::Error::new(Failed("2 of 3 meshes failed".into()));
        assert_eq!(exit_code(&f), 1);
        assert_eq!(exit_code(&anyhow::anyhow!("--times: bad")), 2);
        assert_eq!(plural(1, "body", "bodies"), "1 body");
        assert_eq!(plural(2, "body", "bodies"), "2 bodies");
    }

    #[test]
    fn claims_are_exclusive_and_stale_ones_are_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.landmarks.json");
        let ClaimState::Mine(c) = Claim::take(&out).unwrap() else {
            panic!("first claim refused");
        };
        assert!(matches!(Claim::take(&out).unwrap(), ClaimState::Taken(_)));
        drop(c);
        assert!(!Claim::path_for(&out).exists());
        std::fs::write(Claim::path_for(&out), "4999999").unwrap();
        assert!(matches!(Claim::take(&out).unwrap(), ClaimState::Mine(_)));
    }
}
