//! The README's limits table lists every bound the code enforces, with the value it
//! enforces: each field of `Limits`, each planner budget (`Planner::BUDGETS`), and the file
//! and experiment bounds. A bound added, removed or changed without the README fails here.

use std::collections::BTreeMap;

use sortie_engine::scenario::Limits;

/// `bound → default` from the README's `### Limits` table.
fn readme_table() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = text.split("### Limits").nth(1).expect("README has a ### Limits section");
    section
        .lines()
        .skip_while(|l| !l.starts_with("| bound"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|row| {
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            (cells[1].trim_matches('`').to_owned(), cells[2].to_owned())
        })
        .collect()
}

/// `Limits::default()`'s counted fields, by name, from its Debug form (so a new field is
/// seen without this test naming it).
fn limit_fields() -> Vec<(String, String)> {
    let debug = format!("{:?}", Limits::default());
    let inner = debug.split_once('{').unwrap().1.trim_end_matches('}');
    inner
        .split(", ")
        .filter_map(|f| f.split_once(": "))
        .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
        .filter(|(k, _)| k != "budget_scale" && k != "budget_overrides")
        .collect()
}

#[test]
fn the_readme_lists_every_limit_and_budget_with_its_value() {
    let table = readme_table();
    let mut expected: Vec<(String, String)> = limit_fields();
    assert!(expected.len() >= 12, "Limits fields: {expected:?}");
    for (_, budget) in sortie_systems::planners::all_budgets() {
        expected.push((budget.name.to_owned(), budget.limit.to_string()));
    }
    expected.push(("scenario files of one experiment".into(), sortie::experiment::MAX_SCENARIO_FILES.to_string()));
    expected.push(("runs of one experiment".into(), format!("{}", sortie::experiment::MAX_RUNS)));
    expected.push(("results file".into(), sortie::results::MAX_RESULTS_BYTES.to_string()));
    expected.push(("replay file".into(), sortie_engine::replay::integrity::MAX_REPLAY_BYTES.to_string()));
    for (name, value) in &expected {
        assert_eq!(table.get(name), Some(value), "README's limits table: `{name}` should read {value}");
    }
    let known: Vec<&String> = expected.iter().map(|e| &e.0).collect();
    for name in table.keys() {
        assert!(known.contains(&name), "README's limits table lists `{name}`, which the code does not bound");
    }
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    assert!(
        text.contains(&format!("each line at most {}", sortie::results::MAX_RESULT_LINE_BYTES)),
        "the results line bound"
    );
}
