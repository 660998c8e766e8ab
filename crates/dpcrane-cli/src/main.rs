//! `dpcrane`: plan, simulate and sweep double-pendulum crane motions.
fn main() {
    eprintln!("dpcrane: not yet implemented");
    std::process::exit(2);
}
