//! The integration tests of `imucal`, one binary (tests as modules: one link, not one per file).

mod allan;
mod ellipsoid;
mod export;
mod fit2d_lab;
mod gyro_lab;
mod gyro_sim;
mod lab_files;
mod ml_accuracy;
mod multipos;
mod plot;
mod reader_classes;
mod report;
mod sim_compare;
mod sim_gyro;
mod sim_tumble;
mod support;
