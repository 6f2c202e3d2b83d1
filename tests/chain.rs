//! The chaining runner with the oracle method: every plan step runs or hands over, completion
//! is counted in order, the same episode gives the same result, bad method configs are clear
//! errors.

use std::path::Path;

use m3::chain::{Method, run_episode};
use m3::episode::read_episodes;

#[test]
fn a_prepare_groceries_episode_runs_every_step_and_repeats_exactly() {
    let method = Method::from_file(Path::new("configs/methods/oracle.toml")).unwrap();
    let episode = read_episodes(Path::new("episodes/prepare_groceries/cross_configuration.jsonl.gz")).unwrap().remove(0);
    let result = run_episode(&episode, &method).unwrap();
    // All twelve plan steps are accounted for: a skill that times out hands over to the next.
    assert_eq!(result.outcomes.len(), 12);
    assert!(result.outcomes.iter().all(|o| ["done", "time limit", "task limit", "diverged"].contains(&o.ending)));
    assert_eq!(result.stages, 6);
    assert!(result.stages_completed <= result.stages);
    assert!(result.steps <= 4000, "the task's step limit holds: {}", result.steps);
    assert_eq!(run_episode(&episode, &method).unwrap(), result, "the same episode runs the same way");
}

#[test]
fn a_bad_method_config_is_a_one_line_error() {
    let dir = std::env::temp_dir().join(format!("m3-methods-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read_to_string("configs/methods/oracle.toml").unwrap();
    let swapped = dir.join("swapped.toml");
    std::fs::write(&swapped, good.replace("pick = \"configs/skills/pick_mobile.toml\"", "pick = \"configs/skills/place_mobile.toml\"")).unwrap();
    let text = Method::from_file(&swapped).unwrap_err().to_string();
    assert_eq!(text, format!("method config {}: configs/skills/place_mobile.toml is a place skill, where a pick skill belongs", swapped.display()));
    let missing = dir.join("missing.toml");
    std::fs::write(&missing, good.replace("configs/skills/navigate_region.toml", "configs/skills/nowhere.toml")).unwrap();
    let text = Method::from_file(&missing).unwrap_err().to_string();
    assert!(text.starts_with("env config configs/skills/nowhere.toml: "), "{text}");
    assert!(!text.contains('\n'));
    std::fs::remove_dir_all(&dir).unwrap();
}
