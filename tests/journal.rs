//! An evaluation's journal: an evaluation that resumes runs only the episode runs missing from
//! its journal and writes the same report as one that ran straight through; a torn last line
//! (a process killed mid-write) is dropped and its episode runs again; a method whose configs
//! changed gets no other method's results; a corrupt line is a one-line error naming the file;
//! the runs go episode by episode, every method's alike, and a stopped study says how far they got
//! and how long the rest will take.

use std::path::{Path, PathBuf};

use m3::chain::journal::Journal;
use m3::chain::evaluate::evaluate_together;
use m3::chain::report::Report;
use m3::chain::Method;
use m3::distributed::Solo;
use m3::episode::{Split, Task, read_episodes};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("m3-journal-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The oracle method of `config` on SetTable's first cross-configuration episode from
/// evaluation seeds 3 and 4, journaled in `journal`: the report and, for each episode run it
/// ran, the runs it had left to go then.
fn evaluate(config: &Path, journal: &Path) -> Result<(Report, Vec<usize>), m3::chain::ChainError> {
    let methods = vec![Method::every_seed(config)?];
    let episodes = read_episodes(Path::new("episodes/set_table/cross_configuration.jsonl.gz"))?;
    let mut ran = Vec::new();
    let report = evaluate_together(Task::SetTable, Split::CrossConfiguration, &methods, &episodes[..1], &[3, 4], &Solo, 2, Some(journal), |_, left| ran.push(left))?;
    Ok((report.expect("a worker alone is the leader"), ran))
}

#[test]
fn a_resumed_evaluation_runs_only_what_its_journal_lacks_and_reports_the_same() {
    let dir = scratch("resume");
    let journal = dir.join("journal");
    let oracle = Path::new("configs/methods/oracle.toml");
    let (whole, ran) = evaluate(oracle, &journal).unwrap();
    assert_eq!(ran, [1, 0], "both seeds' runs of the episode ran, and the count of those left went down");
    let file = journal.join("set_table_cross_configuration.rank0.jsonl");
    let text = std::fs::read_to_string(&file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");

    // Killed while writing the second run's line: the first line and a torn half of the second.
    std::fs::write(&file, format!("{}\n{}", lines[0], &lines[1][..lines[1].len() / 2])).unwrap();
    let (resumed, ran) = evaluate(oracle, &journal).unwrap();
    assert_eq!(ran, [0], "only the torn run ran again");
    assert_eq!(resumed, whole, "the same report as the evaluation that ran straight through");
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(text.lines().collect::<Vec<_>>(), lines, "the torn line was cut off before the new one went in");

    let (again, ran) = evaluate(oracle, &journal).unwrap();
    assert_eq!((ran, again), (vec![], whole), "a whole journal runs nothing");

    // The same method with one more line in its config is another method run: nothing is reused.
    let changed = dir.join("changed.toml");
    std::fs::write(&changed, std::fs::read_to_string(oracle).unwrap() + "# changed\n").unwrap();
    assert_ne!(Method::from_file(&changed).unwrap().fingerprint(), Method::from_file(oracle).unwrap().fingerprint());
    let (_, ran) = evaluate(&changed, &journal).unwrap();
    assert_eq!(ran, [1, 0]);

    Journal::remove(&journal, Task::SetTable, Split::CrossConfiguration).unwrap();
    assert!(!file.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_corrupt_journal_line_is_a_one_line_error_that_names_the_file() {
    let dir = scratch("corrupt");
    let journal = dir.join("journal");
    std::fs::create_dir_all(&journal).unwrap();
    let file = journal.join("set_table_cross_configuration.rank1.jsonl");
    std::fs::write(&file, "{\"run\": 1, \"evaluation_seed\": 3}\n").unwrap();
    let message = evaluate(Path::new("configs/methods/oracle.toml"), &journal).err().unwrap().to_string();
    assert!(message.contains("rank1.jsonl") && message.contains("line 1") && !message.contains('\n'), "{message}");
    assert!(std::fs::read(&file).unwrap().starts_with(b"{\"run\": 1"), "the journal is left as it was");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stopped_evaluation_holds_the_same_episodes_of_every_method_and_its_study_says_so() {
    let dir = scratch("order");
    let journal = dir.join("out/evaluation/journal");
    let renamed = dir.join("renamed.toml");
    std::fs::write(&renamed, std::fs::read_to_string("configs/methods/oracle.toml").unwrap().replace("name = \"oracle\"", "name = \"renamed\"")).unwrap();
    let methods = vec![Method::every_seed(Path::new("configs/methods/oracle.toml")).unwrap(), Method::every_seed(&renamed).unwrap()];
    let episodes = read_episodes(Path::new("episodes/set_table/cross_configuration.jsonl.gz")).unwrap();
    let mut order = Vec::new();
    evaluate_together(Task::SetTable, Split::CrossConfiguration, &methods, &episodes[..1], &[3, 4], &Solo, 1, Some(&journal), |name, _| order.push(name.to_string()))
        .unwrap();
    assert_eq!(order, ["oracle", "renamed", "oracle", "renamed"], "each seed's start with every method before the next");

    // Stopped after the first seed: the study says how far its evaluation got, per method.
    let file = journal.join("set_table_cross_configuration.rank0.jsonl");
    let text = std::fs::read_to_string(&file).unwrap();
    let kept: Vec<&str> = text.lines().take(2).collect();
    std::fs::write(&file, kept.join("\n") + "\n").unwrap();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "tasks = [\"set_table\"]\nmethods = [\"configs/methods/oracle.toml\", \"{}\"]\ntrain = \"configs/train/cpu.toml\"\nsplits = [\"cross_configuration\"]\nepisodes = 1\nevaluation_seeds = [3, 4]\n",
            renamed.display()
        ),
    )
    .unwrap();
    let config = m3::chain::study::StudyConfig::from_file(&study).unwrap();
    let said = m3::chain::study::status(&config, &dir.join("out")).unwrap();
    let (_, entries) = Journal::open(&journal, Task::SetTable, Split::CrossConfiguration, 0).unwrap();
    let full = |e: &m3::chain::journal::Entry| if e.result.stages_completed == e.result.stages { "100.0" } else { "0.0" };
    let expected = format!("set_table cross_configuration: 2 of 4 episode runs journaled (oracle 1 runs, {}% full-task; renamed 1 runs, {}% full-task)", full(&entries[0]), full(&entries[1]));
    assert!(said.contains(&expected) && !said.contains(" left"), "without timings.json it gives no time left: {said}");
    // The evaluation's time so far, 120 s for 2 runs, prices the 2 runs it has left.
    std::fs::write(dir.join("out/timings.json"), r#"{"stages": [["evaluate set_table cross_configuration", 120.0]]}"#).unwrap();
    let said = m3::chain::study::status(&config, &dir.join("out")).unwrap();
    assert!(said.contains(&format!("{expected}, about 2 min left at the pace so far")), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}
