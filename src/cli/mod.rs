//! The `quatflux` command: options parsed once by clap, then one handler per subcommand.

mod bench;
mod commands;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

pub use commands::{Interrupted, run};

/// Batch quaternion rotations, chaining, orientation integration, IMU reprocessing and conversions
/// on CSV, NPY and raw float files, streamed in chunks.
#[derive(Parser, Debug)]
#[command(name = "quatflux", version, about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Quaternions in files and options are scalar-first (w, x, y, z) instead of x, y, z, w.
    #[arg(long, global = true)]
    pub scalar_first: bool,
    /// Engine: auto (a real GPU if any, else the CPU), gpu (any adapter, software ones included), cpu.
    /// The GPU kernels are f32: with --precision f64 the CPU engine runs.
    #[arg(long, global = true, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Arithmetic precision of the engine and of the output [default: the inputs' own: f32
    /// when every input is float32 (.npy <f4, .f32), else f64].
    #[arg(long, global = true, value_enum)]
    pub precision: Option<Precision>,
    /// Print nothing but errors (no progress bar, no notes).
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Rows per chunk: inputs stream through in chunks of this many rows, so memory stays
    /// bounded whatever their size.
    #[arg(long, global = true, default_value_t = 1 << 18, value_name = "ROWS")]
    pub chunk_rows: usize,
    /// What to do with an invalid row (NaN, infinity, a zero-norm quaternion, a singular
    /// matrix): stop with an error naming it, leave it out of the output, or write NaN for it.
    #[arg(long, global = true, value_enum, default_value_t = OnInvalid::Error)]
    pub on_invalid: OnInvalid,
    /// Shape of raw .f32/.f64 inputs, rows first (-1: as many as the file holds), e.g. -1,3 or
    /// 1000,8,4. Without it a raw input holds rows of the shape the command reads.
    #[arg(long, global = true, allow_hyphen_values = true, value_name = "SHAPE")]
    pub shape: Option<String>,
}

/// The policy for invalid rows.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnInvalid {
    /// Stop with an error naming the file, row and field.
    Error,
    /// Leave the row out of the output.
    Skip,
    /// Write NaN in the row's output.
    Nan,
}

/// Which engine runs the work.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendArg {
    Auto,
    Gpu,
    Cpu,
}

/// Arithmetic precision.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    F32,
    F64,
}

/// Frame of integration increments.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameArg {
    /// q_k = q_{k−1} ⊗ dq_k (rates measured by the moving sensor).
    Body,
    /// q_k = dq_k ⊗ q_{k−1} (rates expressed in the fixed frame).
    World,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Rotate vectors: out[i] = q[i] ⊗ v[i] ⊗ q[i]* (or one quaternion for all vectors).
    #[command(
        after_help = "Example:\n  quatflux rotate --quats q.csv --vectors v.csv --out rotated.csv\n\n\
        q.csv: header then qx,qy,qz,qw rows (N rows, or 1 row for all vectors); v.csv: x,y,z rows."
    )]
    Rotate(RotateArgs),
    /// Compose row by row: out[i] = left[i] ⊗ right[i] (right applied first).
    #[command(after_help = "Example:\n  quatflux compose --left a.csv --right b.csv --out ab.csv")]
    Compose(ComposeArgs),
    /// Chain K quaternions per row, the first applied first: out[n] = q[n,K−1] ⊗ … ⊗ q[n,0].
    #[command(
        after_help = "Example:\n  quatflux chain --quats steps.csv --out total.csv\n\n\
        steps.csv: 4·K columns per row (q0x,q0y,q0z,q0w,q1x,…)."
    )]
    Chain(ChainArgs),
    /// Integrate gyroscope rates (rad/s) into orientations: row k is the orientation after sample k.
    #[command(
        after_help = "Example:\n  quatflux integrate --gyro gyro.csv --dt 0.005 --out orientation.csv --initial=0,0,0,1\n\n\
        gyro.csv: header then gx,gy,gz rows in rad/s, body frame."
    )]
    Integrate(IntegrateArgs),
    /// Reprocess an IMU log: orientation, earth-frame acceleration (gravity removed), velocity and
    /// position by the trapezoid rule, and the earth-frame magnetic field.
    #[command(
        after_help = "Examples:\n  quatflux imu --input log.csv --out track.csv --dt 0.005 --frame ned\n  \
        quatflux imu --gyro g.csv --accel a.csv --mag m.csv --dt 0.01 --out track.csv --v0=-0.3,0,1\n  \
        quatflux imu --input log.csv --out track.csv --orientation madgwick --beta 0.05\n\n\
        log.csv: a header naming the columns t,gx,gy,gz,ax,ay,az[,mx,my,mz][,qx,qy,qz,qw] in any order\n\
        (rad/s, m/s², any magnetometer unit); --columns maps other names (gx=GyroX,ax=AccX,…).\n\
        The time step is --dt, or read from an evenly spaced t column. Output columns:\n\
        t,qx,qy,qz,qw,ax,ay,az,vx,vy,vz,px,py,pz[,mx,my,mz] in the earth frame."
    )]
    Imu(ImuArgs),
    /// Convert between rotation forms: quat | matrix | rotvec | axis-angle | euler:SEQ.
    #[command(
        after_help = "Example:\n  quatflux convert --from euler:ZYX --to quat --degrees --input angles.csv --out q.csv\n\n\
        Columns: quat 4 (qx,qy,qz,qw), matrix 9 (row-major m00…m22), rotvec 3, axis-angle 4 (ux,uy,uz,angle),\n\
        euler:SEQ 3 angles in sequence order (scipy naming: ZYX intrinsic, xyz extrinsic)."
    )]
    Convert(ConvertArgs),
    /// Time the CPU and GPU engines side by side, with the ceilings measured by the same run.
    #[command(
        after_help = "Example:\n  quatflux bench --sizes 16384,1048576 --json bench.json\n\n\
        Operations: rotate_each, rotate_all, compose_each, chain, euler_to_quat, quat_to_matrix, integrate, imu.\n\
        Every timed result is checked against an f64 reference."
    )]
    Bench(BenchArgs),
    /// Show the engines this build has and the machine they run on.
    Info,
}

#[derive(Args, Debug)]
pub struct RotateArgs {
    /// Quaternions: N rows, or one row applied to every vector.
    #[arg(long)]
    pub quats: PathBuf,
    /// Vectors, x,y,z rows.
    #[arg(long)]
    pub vectors: PathBuf,
    /// Output CSV (written atomically; never one of the inputs).
    #[arg(long)]
    pub out: PathBuf,
    /// Apply the inverse rotations (q* ⊗ v ⊗ q).
    #[arg(long)]
    pub inverse: bool,
}

#[derive(Args, Debug)]
pub struct ComposeArgs {
    /// Left factors (applied second).
    #[arg(long)]
    pub left: PathBuf,
    /// Right factors (applied first).
    #[arg(long)]
    pub right: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct ChainArgs {
    /// Rows of K quaternions, 4·K columns.
    #[arg(long)]
    pub quats: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct IntegrateArgs {
    /// Angular rates, gx,gy,gz rows in rad/s.
    #[arg(long)]
    pub gyro: PathBuf,
    /// Sample period in seconds.
    #[arg(long)]
    pub dt: f64,
    /// Output CSV of orientations.
    #[arg(long)]
    pub out: PathBuf,
    /// Frame of the rates.
    #[arg(long, value_enum, default_value_t = FrameArg::Body)]
    pub frame: FrameArg,
    /// Initial orientation q_{−1} as x,y,z,w (w,x,y,z with --scalar-first).
    #[arg(long, default_value = "0,0,0,1", allow_hyphen_values = true)]
    pub initial: String,
}

/// Where the IMU orientation comes from.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientationArg {
    /// Integrate the gyroscope from --initial.
    Gyro,
    /// Read qx,qy,qz,qw columns of the log, or --quats.
    Given,
    /// Madgwick's filter: gyro + accelerometer (+ magnetometer for heading), gain --beta.
    Madgwick,
    /// Mahony's complementary filter: gains --kp, --ki.
    Mahony,
}

/// The earth frame of the results.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EarthFrameArg {
    /// East, north, up.
    Enu,
    /// North, west, up.
    Nwu,
    /// North, east, down.
    Ned,
}

#[derive(Args, Debug)]
pub struct ImuArgs {
    /// One CSV log holding all the sensor columns (see below).
    #[arg(long, conflicts_with_all = ["gyro", "accel", "mag"])]
    pub input: Option<PathBuf>,
    /// Gyroscope CSV, gx,gy,gz rows (rad/s).
    #[arg(long)]
    pub gyro: Option<PathBuf>,
    /// Accelerometer CSV, ax,ay,az rows (m/s², specific force).
    #[arg(long)]
    pub accel: Option<PathBuf>,
    /// Magnetometer CSV, mx,my,mz rows.
    #[arg(long)]
    pub mag: Option<PathBuf>,
    /// Orientations CSV (qx,qy,qz,qw rows) for --orientation given without --input.
    #[arg(long)]
    pub quats: Option<PathBuf>,
    /// Sample period, seconds (default: from the log's t column).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Where the orientation comes from.
    #[arg(long, value_enum, default_value_t = OrientationArg::Gyro)]
    pub orientation: OrientationArg,
    /// Orientation before sample 0, x,y,z,w (w,x,y,z with --scalar-first).
    #[arg(long, default_value = "0,0,0,1", allow_hyphen_values = true)]
    pub initial: String,
    /// Velocity at sample 0, x,y,z (m/s, earth frame).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub v0: String,
    /// Position at sample 0, x,y,z (m, earth frame).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub p0: String,
    /// Gravity, m/s².
    #[arg(long, default_value_t = 9.80665)]
    pub gravity: f64,
    /// Earth frame of the results.
    #[arg(long, value_enum, default_value_t = EarthFrameArg::Enu)]
    pub frame: EarthFrameArg,
    /// Madgwick's gain β, rad/s (--orientation madgwick).
    #[arg(long, default_value_t = 0.1)]
    pub beta: f64,
    /// Mahony's proportional gain (--orientation mahony).
    #[arg(long, default_value_t = 0.5)]
    pub kp: f64,
    /// Mahony's integral gain, which estimates the gyro bias (--orientation mahony).
    #[arg(long, default_value_t = 0.0)]
    pub ki: f64,
    /// Column names of the log, as NAME=HEADER pairs (e.g. gx=GyroX,gy=GyroY,ax=AccX).
    #[arg(long, default_value = "")]
    pub columns: String,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Operations, comma-separated, or `all`.
    #[arg(long, default_value = "all")]
    pub ops: String,
    /// Backends, comma-separated: cpu, gpu (GPU rows are skipped, with a message, without an adapter).
    #[arg(long, default_value = "cpu,gpu")]
    pub backends: String,
    /// Row counts, comma-separated.
    #[arg(long, default_value = "1024,65536,1048576,4194304")]
    pub sizes: String,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Write the records as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw throughput against size (SVG) to this file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// Input form: quat | matrix | rotvec | axis-angle | euler:SEQ.
    #[arg(long)]
    pub from: String,
    /// Output form: quat | matrix | rotvec | axis-angle | euler:SEQ.
    #[arg(long)]
    pub to: String,
    /// Input CSV.
    #[arg(long)]
    pub input: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Angles (Euler, rotation vector length, axis–angle angle) in degrees instead of radians.
    #[arg(long)]
    pub degrees: bool,
}
