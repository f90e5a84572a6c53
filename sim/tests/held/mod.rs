//! What the tests of held loops share: the shipped scenarios, and radii given in
//! metres for rates no design covers.

use std::path::Path;

use tether_sim::Scenario;

/// A shipped scenario.
pub fn shipped(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    Scenario::load(&path).expect("shipped scenarios parse")
}

/// Gives `s` the radii `"certified"` gives for continuous control (each class's
/// optimal design under the file's bound, R = r + 4 max ε + 2⁻¹⁰ r_p + margin), so
/// that it runs at rates no design covers, outside the guarantee.
pub fn with_continuous_radii(s: &mut Scenario) {
    use tether_design::{ClassRequest, DesignOptions, GuaranteeRadii, Variant, VehicleClass};
    use tether_sim::{EpsilonChoice, EpsilonRule, RadiusChoice, RadiusRule};
    let eps = s
        .file
        .classes
        .iter()
        .map(|c| {
            let class = VehicleClass::new(c.params(), "").unwrap();
            let request = ClassRequest::optimal(class, s.file.bound);
            tether_design::decide_class(&request, &DesignOptions::default())
                .epsilon()
                .expect("certified in continuous time")
        })
        .fold(0.0, f64::max);
    let radii = &mut s.file.radii;
    if radii.epsilon == EpsilonChoice::Rule(EpsilonRule::Certified) {
        radii.epsilon = EpsilonChoice::Value(eps);
    }
    if radii.sensing == RadiusChoice::Rule(RadiusRule::Certified) {
        let least = GuaranteeRadii::new(radii.safety, None, Variant::Communicated, eps);
        radii.sensing = RadiusChoice::Value(least.least_sensing_plus(radii.sensing_margin));
    }
}
