//! One module per subcommand: each has an `Args` (clap) and a `run`.

pub mod allan;
pub mod apply;
pub mod compare;
pub mod ellipse;
pub mod export;
pub mod fit;
pub mod gyro;
pub mod inspect;
pub mod lab;
pub mod multipos;
pub mod naive;
pub mod plotarg;
pub mod ports;
pub mod profiles;
pub mod record;
pub mod report;
pub mod sim;
