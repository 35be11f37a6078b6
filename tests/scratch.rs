use altfuse::params::Params;
#[test]
fn scratch() {
    let mut p = Params::default();
    p.scenario.dt = 0.01;
    let r = altfuse::simulation::simulate(&p).unwrap();
    println!("{}", r.metrics.rmse.estimate.overall);
}
