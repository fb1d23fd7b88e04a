//! Configuration values that name one of a few choices (`search = "cmaes"`,
//! `best_from = "population"`): one table of names per enum, read and
//! written through it, so that a name and its value cannot drift apart.

/// An enum whose values a configuration file names.
pub trait Choice: Copy + PartialEq + Sized + 'static {
    /// Every value with its configuration name.
    const ALL: &'static [(&'static str, Self)];

    /// The value `name` names.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|&(_, c)| c)
    }

    /// Its configuration name.
    fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, c)| *c == self)
            .map_or("", |(n, _)| n)
    }

    /// Every name, as `a, b or c`, for a message refusing another.
    fn names() -> String {
        let names: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
        match names.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => names.concat(),
        }
    }

    /// Every value.
    fn values() -> impl Iterator<Item = Self> {
        Self::ALL.iter().map(|&(_, c)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ga::Initialisation;
    use crate::grounding::MisfitScales;
    use crate::interleave::{BestFrom, RepeatRule};
    use crate::search::Search;

    fn names_round_trip<C: Choice + std::fmt::Debug>(unknown: &str) {
        for &(name, value) in C::ALL {
            assert_eq!(C::from_name(name), Some(value));
            assert_eq!(value.name(), name);
        }
        assert_eq!(C::from_name(unknown), None);
        assert_eq!(C::values().count(), C::ALL.len());
    }

    #[test]
    fn every_choice_is_named_once_and_read_back() {
        names_round_trip::<Search>("pso");
        names_round_trip::<Initialisation>("random");
        names_round_trip::<MisfitScales>("loud");
        names_round_trip::<RepeatRule>("random");
        assert_eq!(RepeatRule::names(), "leader or ranking");
        names_round_trip::<BestFrom>("luckiest");
        assert_eq!(
            BestFrom::names(),
            "measured-lower-bound, measured or population"
        );
    }
}
