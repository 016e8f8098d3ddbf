//! The `fleetplan` command line: `plan` a scenario file or built-in example, `compare` the three
//! planners on a scenario file, or print an `example`.
//!
//! `plan` and `compare` always write one report to standard output (the tables, or with
//! `--format json` the result or comparison document); `--out` additionally writes that document
//! as pretty JSON and `--svg` a drawing.
//! Exit status: 0 on success, 2 for invalid input or usage (the message names the field), 1 for
//! any other failure (unreadable file, geometry failure).

pub(crate) mod args;
mod compare;
pub(crate) mod json;
pub(crate) mod table;

pub use json::to_pretty_json;

use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::ValueEnum;

pub use args::{
    Cli, Command, CompareArgs, ExampleArgs, ExampleName, InputLimits, OutputFormat, PlanArgs,
    WarehouseOptions, WarehouseSize,
};

use crate::budget::MemoryBudget;
use crate::comparison::compare_validated;
use crate::deadline::Deadline;
use crate::error::{FieldPath, InvalidInput, PlanError};
use crate::planner::{plan_with, PlanOptions, RequestSpaces};
use crate::render;
use crate::sample_maps::{paper_scenario, warehouse_robot_capacity, warehouse_scenario, MAX_WAREHOUSE_RACKS};
use crate::scenario::Scenario;
use crate::validate::validate_scenario;

/// Exit status for invalid input, as clap uses for usage errors.
const EXIT_INVALID_INPUT: u8 = 2;
/// Exit status for every other failure.
const EXIT_FAILURE: u8 = 1;

/// Runs one command, writing its report to `stdout`.
pub fn run(cli: &Cli, stdout: &mut dyn Write) -> anyhow::Result<()> {
    match &cli.command {
        Command::Plan(args) => run_plan(args, stdout),
        Command::Compare(args) => run_compare(args, stdout),
        Command::Example(args) => run_example(args, stdout),
        Command::Serve(config) => run_serve(config),
        Command::Openapi => Ok(stdout.write_all(crate::api::openapi::openapi_json().as_bytes())?),
    }
}

/// Runs the service on a multi-threaded tokio runtime whose blocking pool holds the planning
/// workers, until SIGTERM or ctrl-c. Blocking work still running when the server has stopped
/// (a job past its deadline) gets one more second, then the process exits without it.
fn run_serve(config: &crate::api::ServeConfig) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(config.planning_workers.max(1) + 4)
        .build()?;
    let served = runtime.block_on(crate::api::serve(config.clone()));
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    served
}

/// A command-line option with a value the command cannot use; the message names the option.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The process exit status for a failed command: 2 when the input or usage was invalid or over a limit, 1
/// otherwise.
pub fn exit_code(error: &anyhow::Error) -> u8 {
    let invalid = error.downcast_ref::<InvalidInput>().is_some()
        || error.downcast_ref::<UsageError>().is_some()
        || matches!(
            error.downcast_ref::<PlanError>(),
            Some(PlanError::Invalid(_) | PlanError::LimitExceeded(_))
        );
    if invalid {
        EXIT_INVALID_INPUT
    } else {
        EXIT_FAILURE
    }
}

/// The built-in scenario `name`; `size` applies to the warehouse only.
pub fn example_scenario(name: ExampleName, size: WarehouseSize) -> Scenario {
    match name {
        ExampleName::Paper => paper_scenario(),
        ExampleName::Warehouse => warehouse_scenario(size.columns, size.rows, size.robots),
    }
}

fn run_plan(args: &PlanArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let started = Instant::now();
    let (mut scenario, source) = match (&args.scenario, args.example) {
        (Some(path), _) => (
            read_scenario_within(path, &args.limits)?,
            path.display().to_string(),
        ),
        (None, Some(name)) => (
            example_scenario(name, WarehouseSize::DEFAULT),
            format!("built-in example {}", example_label(name)),
        ),
        (None, None) => anyhow::bail!("give a scenario file or --example NAME"),
    };
    if let Some(algorithm) = args.algorithm {
        scenario.algorithm = algorithm;
    }
    if let Some(search) = args.search {
        scenario.parameters.search = search;
    }

    check_limits(&scenario, &args.limits).with_context(|| source.clone())?;
    let spaces = RequestSpaces::within(MemoryBudget::mib(args.limits.memory_mib));
    let result = {
        let _progress = Progress::start(format!("planning {source}"));
        plan_with(&scenario, PlanOptions::on(&spaces))
    }
    .map_err(planning_error)
    .with_context(|| source.clone())?;

    let output = Output {
        source: &source,
        started,
        format: args.output.format,
        out: args.output.out.as_deref(),
        svg: args.output.svg.as_deref(),
    };
    output.write(
        &result,
        "result",
        || {
            let options = render::DrawOptions {
                candidates: args.output.candidates,
            };
            render::plan_drawing(&scenario, &result, &options, &spaces)
                .context("computing the inflated obstacles for the drawing")
        },
        |wall_ms| table::plan_report(&result, wall_ms),
        stdout,
    )
}

fn run_compare(args: &CompareArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let started = Instant::now();
    let source = args.scenario.display().to_string();
    let scenario = read_scenario_within(&args.scenario, &args.limits)?;
    check_limits(&scenario, &args.limits).with_context(|| source.clone())?;
    let spaces = RequestSpaces::within(MemoryBudget::mib(args.limits.memory_mib));
    let comparison = {
        let _progress = Progress::start(format!("comparing the planners on {source}"));
        validate_scenario(&scenario)
            .map_err(PlanError::from)
            .and_then(|()| compare_validated(&scenario, &spaces, &Deadline::none()))
    }
    .map_err(planning_error)
    .with_context(|| source.clone())?;

    let output = Output {
        source: &source,
        started,
        format: args.output.format,
        out: args.output.out.as_deref(),
        svg: args.output.svg.as_deref(),
    };
    output.write(
        &comparison,
        "comparison",
        || {
            let options = render::DrawOptions {
                candidates: args.output.candidates,
            };
            render::compare::comparison_drawing(&scenario, &comparison, &options)
                .context("computing the inflated obstacles for the drawing")
        },
        |wall_ms| compare::compare_report(&comparison, wall_ms),
        stdout,
    )
}

/// Where `plan` and `compare` put what they computed.
struct Output<'a> {
    /// The scenario's origin, for the table's heading.
    source: &'a str,
    /// When the command started (the table reports the wall time since).
    started: Instant,
    format: OutputFormat,
    out: Option<&'a Path>,
    svg: Option<&'a Path>,
}

impl Output<'_> {
    /// Writes the drawing (`draw`) to `--svg`, the pretty JSON of `document` to `--out`, then the
    /// table (`table`, given the wall milliseconds) or the JSON to `stdout`. `what` names the
    /// document in error messages.
    fn write<T: serde::Serialize>(
        &self,
        document: &T,
        what: &str,
        draw: impl FnOnce() -> anyhow::Result<String>,
        table: impl FnOnce(f64) -> String,
        stdout: &mut dyn Write,
    ) -> anyhow::Result<()> {
        if let Some(path) = self.svg {
            write_file(path, &draw()?)?;
        }
        let json = json::to_pretty_json(document).with_context(|| format!("serialising the {what}"))?;
        if let Some(path) = self.out {
            write_file(path, &json)?;
        }
        match self.format {
            OutputFormat::Table => {
                let wall_ms = self.started.elapsed().as_secs_f64() * 1e3;
                write!(stdout, "scenario: {}\n{}", self.source, table(wall_ms))?;
            }
            OutputFormat::Json => stdout.write_all(json.as_bytes())?,
        }
        Ok(())
    }
}

/// A planning error for the command line: invalid input is shown as the bare `field: message`
/// (PlanError's own Display and its source would repeat it).
fn planning_error(error: PlanError) -> anyhow::Error {
    match error {
        PlanError::Invalid(invalid) => anyhow::Error::new(invalid),
        other => anyhow::Error::new(other),
    }
}

fn example_label(name: ExampleName) -> String {
    name.to_possible_value()
        .map_or_else(String::new, |value| value.get_name().to_owned())
}

/// The warehouse size of `fleetplan example NAME` with `options`: the options apply to the
/// warehouse only; it needs at least one rack column, row and robot, at most
/// [`MAX_WAREHOUSE_RACKS`] racks, and no more robots than it has separated places for
/// ([`warehouse_robot_capacity`]).
pub fn example_size(name: ExampleName, options: &WarehouseOptions) -> Result<WarehouseSize, UsageError> {
    if name == ExampleName::Paper {
        if let Some(option) = options.first_given() {
            return Err(UsageError(format!(
                "{option} applies to `example warehouse` only; the paper map has a fixed size"
            )));
        }
        return Ok(WarehouseSize::DEFAULT);
    }
    let size = options.size();
    for (option, value) in [
        ("--columns", size.columns),
        ("--rows", size.rows),
        ("--robots", size.robots),
    ] {
        if value == 0 {
            return Err(UsageError(format!("{option} must be at least 1, got 0")));
        }
    }
    let racks = size.columns.saturating_mul(size.rows);
    if racks > MAX_WAREHOUSE_RACKS {
        let option = if size.columns >= size.rows {
            "--columns"
        } else {
            "--rows"
        };
        return Err(UsageError(format!(
            "{option}: {} × {} racks exceed the limit of {MAX_WAREHOUSE_RACKS} racks",
            size.columns, size.rows
        )));
    }
    let capacity = warehouse_robot_capacity(size.columns, size.rows);
    if size.robots > capacity {
        return Err(UsageError(format!(
            "--robots {}: a {} × {} warehouse has separated start and goal places for at most \
             {capacity} robots",
            size.robots, size.columns, size.rows
        )));
    }
    Ok(size)
}

fn run_example(args: &ExampleArgs, stdout: &mut dyn Write) -> anyhow::Result<()> {
    let size = example_size(args.name, &args.warehouse)?;
    let scenario = example_scenario(args.name, size);
    let document = json::to_pretty_json(&scenario).context("serialising the scenario")?;
    match &args.out {
        Some(path) => write_file(path, &document),
        None => Ok(stdout.write_all(document.as_bytes())?),
    }
}

/// Reads and decodes a scenario file; errors start with the file name.
pub fn read_scenario(path: &Path) -> anyhow::Result<Scenario> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    crate::decode::parse_scenario(&text).with_context(|| path.display().to_string())
}

/// [`read_scenario`] refusing, before reading, a file larger than `limits.max_file_bytes`.
fn read_scenario_within(path: &Path, limits: &InputLimits) -> anyhow::Result<Scenario> {
    let bytes = std::fs::metadata(path)
        .with_context(|| format!("reading {}", path.display()))?
        .len();
    if bytes > limits.max_file_bytes {
        return Err(anyhow::Error::new(InvalidInput::new(
            FieldPath::root(),
            format!(
                "the file has {bytes} bytes, more than the limit of {} (--max-file-bytes)",
                limits.max_file_bytes
            ),
        )))
        .with_context(|| path.display().to_string());
    }
    read_scenario(path)
}

/// The service's robot and vertex limits, as invalid input naming the field.
fn check_limits(scenario: &Scenario, limits: &InputLimits) -> Result<(), InvalidInput> {
    let root = FieldPath::root();
    if scenario.robots.len() > limits.max_robots {
        return Err(InvalidInput::new(
            root.key("robots"),
            format!(
                "{} robots exceed the limit of {} (--max-robots)",
                scenario.robots.len(),
                limits.max_robots
            ),
        ));
    }
    let vertices: usize = scenario
        .workspace
        .obstacles
        .iter()
        .map(|o| o.vertices.len())
        .sum();
    if vertices > limits.max_vertices {
        return Err(InvalidInput::new(
            root.key("workspace").key("obstacles"),
            format!(
                "{vertices} obstacle vertices exceed the limit of {} (--max-vertices)",
                limits.max_vertices
            ),
        ));
    }
    Ok(())
}

/// Seconds of work before the first progress line, and between two.
const PROGRESS_FIRST: Duration = Duration::from_secs(2);
const PROGRESS_EVERY: Duration = Duration::from_secs(5);

/// A progress line on standard error while long work runs: nothing for the first
/// [`PROGRESS_FIRST`], then `fleetplan: <what>: N s…` every [`PROGRESS_EVERY`] until dropped.
struct Progress {
    done: Option<std::sync::mpsc::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    fn start(what: String) -> Self {
        Self::start_with(what, PROGRESS_FIRST, PROGRESS_EVERY, Box::new(std::io::stderr()))
    }

    fn start_with(what: String, first: Duration, every: Duration, mut out: Box<dyn Write + Send>) -> Self {
        let (done, finished) = std::sync::mpsc::channel::<()>();
        let thread = std::thread::spawn(move || {
            let started = Instant::now();
            let mut wait = first;
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(wait) {
                let _ = writeln!(
                    out,
                    "fleetplan: {what}: still working after {:.0} s",
                    started.elapsed().as_secs_f64()
                );
                wait = every;
            }
        });
        Self {
            done: Some(done),
            thread: Some(thread),
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        drop(self.done.take());
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn write_file(path: &Path, contents: &str) -> anyhow::Result<()> {
    std::fs::write(path, contents).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer into a shared buffer.
    #[derive(Clone, Default)]
    struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(bytes);
            Ok(bytes.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn long_work_gets_progress_lines_and_short_work_none() {
        let long = Shared::default();
        let progress = Progress::start_with(
            "planning x.json".to_owned(),
            Duration::from_millis(1),
            Duration::from_millis(1),
            Box::new(long.clone()),
        );
        while long
            .0
            .lock()
            .unwrap()
            .iter()
            .filter(|&&byte| byte == b'\n')
            .count()
            < 2
        {
            std::thread::yield_now();
        }
        drop(progress);
        let text = String::from_utf8(long.0.lock().unwrap().clone()).unwrap();
        assert!(
            text.starts_with("fleetplan: planning x.json: still working after"),
            "{text}"
        );

        let short = Shared::default();
        drop(Progress::start_with(
            "planning y.json".to_owned(),
            Duration::from_secs(3600),
            Duration::from_secs(3600),
            Box::new(short.clone()),
        ));
        assert!(
            short.0.lock().unwrap().is_empty(),
            "dropped before the first line"
        );
    }

    #[test]
    fn invalid_input_exits_with_two_even_behind_context() {
        let invalid = InvalidInput::new(crate::error::FieldPath::root().key("robots"), "empty");
        let error = anyhow::Error::new(invalid.clone()).context("map.json");
        assert_eq!(exit_code(&error), 2);
        assert_eq!(format!("{error:#}"), "map.json: robots: empty");
        let error = anyhow::Error::new(PlanError::Invalid(invalid)).context("map.json");
        assert_eq!(exit_code(&error), 2);
        let error = anyhow::Error::new(PlanError::Geometry(
            crate::error::GeometryError::TrajectoryOutOfOrder,
        ));
        assert_eq!(exit_code(&error), 1);
    }

    #[test]
    fn example_command_prints_the_scenario() {
        let cli = Cli {
            command: Command::Example(ExampleArgs {
                name: ExampleName::Warehouse,
                warehouse: WarehouseOptions {
                    columns: Some(3),
                    rows: Some(2),
                    robots: Some(2),
                },
                out: None,
            }),
        };
        let mut stdout = Vec::new();
        run(&cli, &mut stdout).unwrap();
        let scenario = crate::decode::parse_scenario(std::str::from_utf8(&stdout).unwrap()).unwrap();
        assert_eq!(scenario, warehouse_scenario(3, 2, 2));
    }
}
