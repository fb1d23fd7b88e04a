//! Argument types shared by several subcommands.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use fuzzy_nostd::Behaviour;

/// A clap parser for a behaviour name (`walk`, `kick`): the possible values
/// show in `--help`, and a wrong name gets clap's "possible values" message.
pub fn behaviour() -> impl TypedValueParser<Value = Behaviour> {
    PossibleValuesParser::new(Behaviour::ALL.map(Behaviour::name)).try_map(|name: String| {
        Behaviour::from_name(&name).ok_or_else(|| format!("unknown behaviour `{name}`"))
    })
}
