//! The `sortie` package's library half: experiments and batch runs, reports, figures, and
//! the CLI's file output. The binary (`main.rs`) is argument parsing on top of it.

pub mod batch;
pub mod experiment;
pub mod export;
pub mod job;
pub mod live;
pub mod output;
pub mod plot;
pub mod report;
pub mod results;
pub use sortie_systems::stats;
pub mod svg;
pub mod tables;
pub mod worker;
