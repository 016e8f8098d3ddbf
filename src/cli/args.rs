//! The command line, as typed clap structures: every option of every subcommand lives here.

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::api::ServeConfig;
use crate::scenario::{Algorithm, Search};

/// Collision-free route planning for robot fleets in 2D polygonal workspaces (MRPP, CA, OCA).
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "fleetplan", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, PartialEq, Subcommand)]
pub enum Command {
    /// Plan every robot of a scenario, print a table and optionally write the JSON result and an SVG.
    Plan(PlanArgs),
    /// Plan a scenario with MRPP, CA and OCA and print the paper-style comparison tables (lengths
    /// and their percentage differences, arrival times, clearances, separation, graph sizes, λ2,
    /// computation time).
    Compare(CompareArgs),
    /// Print or write one of the built-in sample scenarios as scenario JSON.
    Example(ExampleArgs),
    /// Run the HTTP planning service (every flag also reads an environment variable).
    Serve(ServeConfig),
    /// Print the service's OpenAPI document (as committed at openapi/openapi.json).
    Openapi,
}

/// Options of `fleetplan plan`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct PlanArgs {
    /// Scenario JSON file to plan.
    #[arg(value_name = "SCENARIO.json", required_unless_present = "example")]
    pub scenario: Option<PathBuf>,
    /// Plan a built-in sample scenario instead of a file (`paper` is examples/paper.json,
    /// `warehouse` is examples/warehouse-500.json).
    #[arg(long, value_name = "NAME", conflicts_with = "scenario")]
    pub example: Option<ExampleName>,
    /// Planner to use instead of the scenario's `algorithm`.
    #[arg(long)]
    pub algorithm: Option<Algorithm>,
    /// Graph search to use instead of the scenario's `parameters.search`.
    #[arg(long)]
    pub search: Option<Search>,
    #[command(flatten)]
    pub output: OutputOptions,
    #[command(flatten)]
    pub limits: InputLimits,
}

/// Options of `fleetplan compare`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct CompareArgs {
    /// Scenario JSON file to plan; its `algorithm` is ignored, everything else (coordination,
    /// parameters) applies to all three planners.
    #[arg(value_name = "SCENARIO.json")]
    pub scenario: PathBuf,
    #[command(flatten)]
    pub output: OutputOptions,
    #[command(flatten)]
    pub limits: InputLimits,
}

/// Where `plan` and `compare` put what they computed: standard output, a JSON file, a drawing.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct OutputOptions {
    /// What to print on standard output: the human-readable tables or the JSON document (the
    /// result, or the comparison).
    #[arg(long, value_enum, default_value_t = OutputFormat::Table)]
    pub format: OutputFormat,
    /// Write the JSON document (pretty-printed; a comparison holds the three full results) to
    /// this file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the map, the inflated obstacles and the planned paths into this SVG file (for
    /// `compare`, the three plans side by side: MRPP, CA, OCA).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Also mark the CA and OCA candidate detour waypoints in the `--svg` drawing.
    #[arg(long, requires = "svg")]
    pub candidates: bool,
}

/// Size limits of `plan` and `compare`: the service's, with its defaults, so that a scenario
/// the service would refuse is refused here too instead of exhausting the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Args)]
pub struct InputLimits {
    /// Largest scenario file, bytes (the service's `--body-limit-bytes`).
    #[arg(long, value_name = "BYTES", default_value_t = 10 * 1024 * 1024)]
    pub max_file_bytes: u64,
    /// Most robots (the service's `--max-robots`).
    #[arg(long, value_name = "N", default_value_t = 500)]
    pub max_robots: usize,
    /// Most obstacle vertices (the service's `--max-vertices`).
    #[arg(long, value_name = "N", default_value_t = 200_000)]
    pub max_vertices: usize,
    /// Memory budget of the geometry (inflated obstacles, their union, visibility graphs), MiB
    /// (the service's `--request-memory-mib`).
    #[arg(long, value_name = "MIB", default_value_t = 256)]
    pub memory_mib: u64,
}

/// Options of `fleetplan example`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ExampleArgs {
    /// Which sample scenario.
    #[arg(value_name = "NAME")]
    pub name: ExampleName,
    #[command(flatten)]
    pub warehouse: WarehouseOptions,
    /// Write the scenario to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// The size options of `fleetplan example warehouse`, as given (refused for `paper`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Args)]
pub struct WarehouseOptions {
    /// Rack columns (along x, 2 m apart), warehouse only [default: 25].
    #[arg(long)]
    pub columns: Option<usize>,
    /// Rack rows (along y, 3.6 m apart), warehouse only [default: 20].
    #[arg(long)]
    pub rows: Option<usize>,
    /// Robots, starting along the walls, warehouse only [default: 8].
    #[arg(long)]
    pub robots: Option<usize>,
}

impl WarehouseOptions {
    /// The first option given, as typed (`--columns`), if any.
    pub fn first_given(&self) -> Option<&'static str> {
        [
            (self.columns, "--columns"),
            (self.rows, "--rows"),
            (self.robots, "--robots"),
        ]
        .into_iter()
        .find_map(|(value, name)| value.map(|_| name))
    }

    /// The size asked for, with the defaults of [`WarehouseSize::DEFAULT`] for what is not given.
    pub fn size(&self) -> WarehouseSize {
        WarehouseSize {
            columns: self.columns.unwrap_or(WarehouseSize::DEFAULT.columns),
            rows: self.rows.unwrap_or(WarehouseSize::DEFAULT.rows),
            robots: self.robots.unwrap_or(WarehouseSize::DEFAULT.robots),
        }
    }
}

/// Size of a generated warehouse.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WarehouseSize {
    /// Rack columns (along x, 2 m apart).
    pub columns: usize,
    /// Rack rows (along y, 3.6 m apart).
    pub rows: usize,
    /// Robots, starting along the walls.
    pub robots: usize,
}

impl WarehouseSize {
    /// The 500-rack warehouse of `examples/warehouse-500.json`.
    pub const DEFAULT: WarehouseSize = WarehouseSize {
        columns: 25,
        rows: 20,
        robots: 8,
    };
}

/// The built-in sample scenarios of [`crate::sample_maps`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExampleName {
    /// The paper-like 10 m × 9 m map with 13 obstacles and 5 robots.
    Paper,
    /// A rack-grid warehouse (25 × 20 racks and 8 robots unless sized otherwise).
    Warehouse,
}

/// What `fleetplan plan` and `fleetplan compare` print on standard output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// Human-readable tables: for `plan` one row per robot, then the summary and timings; for
    /// `compare` one table per measure with a column per planner.
    Table,
    /// The pretty-printed JSON document (the result, or the comparison).
    Json,
}

impl ValueEnum for Algorithm {
    fn value_variants<'a>() -> &'a [Self] {
        &Algorithm::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let help = match self {
            Algorithm::Mrpp => "visibility graph and shortest path (paper A.3)",
            Algorithm::Ca => "central algorithm: detours around obstacles on the start-goal line (A.4)",
            Algorithm::Oca => {
                "optimisation central algorithm: CA with safety distance and clearance cost (A.5)"
            }
        };
        Some(PossibleValue::new(self.name()).help(help))
    }
}

impl ValueEnum for Search {
    fn value_variants<'a>() -> &'a [Self] {
        &[Search::Dijkstra, Search::Astar]
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(match self {
            Search::Dijkstra => PossibleValue::new("dijkstra").help("Dijkstra's algorithm (the paper's)"),
            Search::Astar => PossibleValue::new("astar").help("A* with the Euclidean heuristic"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn command_line_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn plan_accepts_a_file_and_overrides() {
        let cli = Cli::try_parse_from([
            "fleetplan",
            "plan",
            "map.json",
            "--algorithm",
            "ca",
            "--search",
            "astar",
            "--out",
            "result.json",
        ])
        .unwrap();
        let Command::Plan(args) = cli.command else {
            panic!("expected plan");
        };
        assert_eq!(args.scenario, Some(PathBuf::from("map.json")));
        assert_eq!(args.algorithm, Some(Algorithm::Ca));
        assert_eq!(args.search, Some(Search::Astar));
        assert_eq!(args.output.out, Some(PathBuf::from("result.json")));
        assert_eq!(args.output.format, OutputFormat::Table);
    }

    #[test]
    fn plan_needs_exactly_one_of_file_and_example() {
        assert!(Cli::try_parse_from(["fleetplan", "plan"]).is_err());
        assert!(Cli::try_parse_from(["fleetplan", "plan", "map.json", "--example", "paper"]).is_err());
        assert!(Cli::try_parse_from(["fleetplan", "plan", "--example", "paper"]).is_ok());
    }

    #[test]
    fn unknown_algorithm_is_rejected() {
        assert!(Cli::try_parse_from(["fleetplan", "plan", "map.json", "--algorithm", "rrt"]).is_err());
    }

    #[test]
    fn compare_takes_a_file_and_the_outputs() {
        let cli = Cli::try_parse_from([
            "fleetplan",
            "compare",
            "map.json",
            "--svg",
            "compare.svg",
            "--format",
            "json",
        ])
        .unwrap();
        let Command::Compare(args) = cli.command else {
            panic!("expected compare");
        };
        assert_eq!(args.scenario, PathBuf::from("map.json"));
        assert_eq!(args.output.svg, Some(PathBuf::from("compare.svg")));
        assert_eq!(args.output.out, None);
        assert_eq!(args.output.format, OutputFormat::Json);
        assert!(Cli::try_parse_from(["fleetplan", "compare"]).is_err());
    }

    #[test]
    fn example_defaults_to_the_500_rack_warehouse() {
        let cli = Cli::try_parse_from(["fleetplan", "example", "warehouse"]).unwrap();
        let Command::Example(args) = cli.command else {
            panic!("expected example");
        };
        assert_eq!(args.name, ExampleName::Warehouse);
        assert_eq!(args.warehouse.size(), WarehouseSize::DEFAULT);
        assert_eq!(args.warehouse.first_given(), None);
        let cli = Cli::try_parse_from(["fleetplan", "example", "paper", "--rows", "3"]).unwrap();
        let Command::Example(args) = cli.command else {
            panic!("expected example");
        };
        assert_eq!(args.warehouse.first_given(), Some("--rows"));
    }
}
