//! Prints the protocol's JSON Schema (what proto/schema.json holds):
//! `cargo run -p hrrtc-proto --example schema > proto/schema.json`.

fn main() {
    let doc = hrrtc_proto::schema::document();
    println!(
        "{}",
        serde_json::to_string_pretty(&doc).expect("a JSON value prints")
    );
}
