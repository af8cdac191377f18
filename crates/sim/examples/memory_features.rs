//! Prints the memory model's features and prediction for a configuration
//! given as `--set` arguments (used to fit the model): one CSV row.
use binc_sim::memory::{Features, predicted_mb};
use binc_sim::{Config, InitialState, Overrides};

fn main() {
    let set: Vec<String> = std::env::args().skip(1).collect();
    let cfg = Config::resolve(&Overrides { set, ..Overrides::default() }).expect("configuration");
    let init = InitialState::from_config(&cfg).expect("placement");
    let f = Features::measure(&cfg, &init);
    println!(
        "{},{:.3},{:.3},{:.0},{:.0},{:.0},{:.1}",
        f.n,
        f.short_degree,
        f.long_degree,
        f.short_pairs,
        f.long_pairs,
        f.both_pairs,
        predicted_mb(&cfg, &f)
    );
}
