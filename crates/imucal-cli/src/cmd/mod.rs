//! One module per subcommand: each has an `Args` (clap) and a `run`.

pub mod align;
pub mod allan;
pub mod apply;
pub mod compare;
pub mod ellipse;
pub mod export;
pub mod fit;
pub mod gyro;
pub mod inspect;
pub mod lab;
pub mod live;
pub mod multipos;
pub mod naive;
pub mod plotarg;
pub mod ports;
pub mod profiles;
pub mod record;
pub mod report;
pub mod sim;

/// The sensor a `--sensor accel|gyro|mag` names (`None` when not given); an error naming
/// the choices otherwise.
pub fn sensor_named(name: Option<&str>) -> anyhow::Result<Option<imucal::core::SensorKind>> {
    name.map(|s| {
        imucal::core::SensorKind::from_name(s).ok_or_else(|| {
            imucal::Error::Input(format!("--sensor {s:?}: expected accel, gyro or mag")).into()
        })
    })
    .transpose()
}
