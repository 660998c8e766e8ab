use dpcrane_core::{plan, scenario::Method, Scenario};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args[1].parse().unwrap();
    let m: usize = args[2].parse().unwrap();
    let runs: usize = args[3].parse().unwrap();
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    s.planner.optimal.coefficients = n;
    s.planner.optimal.lp_grid_points = m;
    if let Some(p) = args.get(4) {
        s.planner.optimal.degree = p.parse().unwrap();
    }
    let cpu = || {
        let st = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
        let r = &st[st.rfind(')').unwrap() + 2..];
        let f: Vec<&str> = r.split_whitespace().collect();
        (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
    };
    let c0 = cpu();
    let mut last = None;
    for _ in 0..runs {
        last = Some(plan(&s));
    }
    println!("cpu per plan {:.1} ms", (cpu() - c0) / runs as f64 * 1e3);
    match last.unwrap() {
        Ok(p) => println!(
            "n={n} m={m}: T={:.5} solves={} usage={:.6}",
            p.transport_time,
            p.feasibility_checks,
            p.usage.max()
        ),
        Err(e) => println!("n={n} m={m}: {e}"),
    }
}
