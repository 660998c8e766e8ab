//! Single-pendulum cranes (`crane.model = "single"`): maps, plan, simulation.

use dpcrane_core::scenario::CraneModel;
use dpcrane_core::{plan, Scenario};

fn single() -> Scenario {
    let mut s = Scenario::paper();
    s.crane.model = CraneModel::Single;
    s
}

#[test]
fn scratch() {
    let p = plan(&single()).unwrap();
    println!("single T* = {} usage {}", p.transport_time, p.usage.summary());
    let d = plan(&Scenario::paper()).unwrap();
    println!("double T* = {} usage {}", d.transport_time, d.usage.summary());
}
