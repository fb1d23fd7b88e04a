//! Argument types shared by several subcommands.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use fuzzy_nostd::Behaviour;
use gaitlab_host::experiment::ceiling::Optimiser;

/// A clap parser for a behaviour name (`walk`, `kick`): the possible values
/// show in `--help`, and a wrong name gets clap's "possible values" message.
pub fn behaviour() -> impl TypedValueParser<Value = Behaviour> {
    PossibleValuesParser::new(Behaviour::ALL.map(Behaviour::name)).try_map(|name: String| {
        Behaviour::from_name(&name).ok_or_else(|| format!("unknown behaviour `{name}`"))
    })
}

/// A clap parser for the ceiling's optimiser (`cmaes`, `ga`).
pub fn optimiser() -> impl TypedValueParser<Value = Optimiser> {
    PossibleValuesParser::new(Optimiser::ALL.map(Optimiser::name)).try_map(|name: String| {
        Optimiser::from_name(&name).ok_or_else(|| format!("unknown optimiser `{name}`"))
    })
}
