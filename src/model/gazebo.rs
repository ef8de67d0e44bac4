//! The Gazebo ray sensors a description carries (`<gazebo reference="LINK"><sensor type="ray">`,
//! `gpu_ray` or `gpu_lidar`, as URDF extensions; urdf-rs reads past them): their link and the
//! figures they give a simulated scanner (samples, angle range, range limits, update rate, the
//! Gaussian noise's σ). Figures a sensor leaves out are `None`.

use xml::reader::{EventReader, XmlEvent};

/// The sensor types that are a 2D scanner.
const RAY_TYPES: [&str; 3] = ["ray", "gpu_ray", "gpu_lidar"];

/// One ray sensor of a description.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RaySensor {
    /// The link it is on (the `<gazebo>` block's `reference`).
    pub link: String,
    /// Rays per scan (`scan/horizontal/samples`).
    pub samples: Option<u32>,
    /// The first ray's angle (rad).
    pub angle_min: Option<f64>,
    /// The last ray's angle (rad).
    pub angle_max: Option<f64>,
    /// Nearest reading (m).
    pub range_min: Option<f64>,
    /// Farthest reading (m).
    pub range_max: Option<f64>,
    /// Scans a second (`update_rate`, Hz).
    pub rate_hz: Option<f64>,
    /// The readings' noise σ (`noise/stddev`, m).
    pub noise_sigma_m: Option<f64>,
}

/// Every ray sensor in expanded URDF `text`, in the order they come.
pub fn ray_sensors(text: &str) -> Vec<RaySensor> {
    let mut sensors = Vec::new();
    // The open elements' names, the `<gazebo>` block's reference, and the sensor being read.
    let mut path: Vec<String> = Vec::new();
    let mut reference: Option<String> = None;
    let mut current: Option<(RaySensor, usize)> = None;
    for event in EventReader::new(text.as_bytes()) {
        let Ok(event) = event else {
            break;
        };
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                let attribute = |key: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == key)
                        .map(|a| a.value.clone())
                };
                match name.local_name.as_str() {
                    "gazebo" => reference = attribute("reference"),
                    "sensor" if current.is_none() => {
                        let ray =
                            attribute("type").is_some_and(|t| RAY_TYPES.contains(&t.as_str()));
                        if let (true, Some(link)) = (ray, &reference) {
                            let sensor = RaySensor {
                                link: link.clone(),
                                ..RaySensor::default()
                            };
                            current = Some((sensor, path.len()));
                        }
                    }
                    _ => {}
                }
                path.push(name.local_name);
            }
            XmlEvent::Characters(text) => {
                if let Some((sensor, depth)) = &mut current {
                    read_figure(sensor, &path[*depth + 1..], text.trim());
                }
            }
            XmlEvent::EndElement { name } => {
                path.pop();
                if current
                    .as_ref()
                    .is_some_and(|(_, depth)| path.len() == *depth)
                {
                    sensors.extend(current.take().map(|(sensor, _)| sensor));
                }
                if name.local_name == "gazebo" {
                    reference = None;
                }
            }
            _ => {}
        }
    }
    sensors
}

/// Notes `text`, the content of the element at `path` under a sensor, where it is a figure.
fn read_figure(sensor: &mut RaySensor, path: &[String], text: &str) {
    let names: Vec<&str> = path.iter().map(String::as_str).collect();
    let number = text.parse::<f64>().ok();
    match names.as_slice() {
        ["update_rate"] => sensor.rate_hz = number,
        [_, "scan", "horizontal", "samples"] => sensor.samples = text.parse().ok(),
        [_, "scan", "horizontal", "min_angle"] => sensor.angle_min = number,
        [_, "scan", "horizontal", "max_angle"] => sensor.angle_max = number,
        [_, "range", "min"] => sensor.range_min = number,
        [_, "range", "max"] => sensor.range_max = number,
        [_, "noise", "stddev"] => sensor.noise_sigma_m = number,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gazebo_ray_sensor_gives_its_link_and_figures() {
        let text = r#"<robot name="r">
          <link name="base_scan"/>
          <gazebo reference="base_scan">
            <material>Gazebo/FlatBlack</material>
            <sensor type="ray" name="lds">
              <pose>0 0 0 0 0 0</pose>
              <update_rate>5</update_rate>
              <ray>
                <scan><horizontal>
                  <samples>360</samples><resolution>1</resolution>
                  <min_angle>0.0</min_angle><max_angle>6.1</max_angle>
                </horizontal></scan>
                <range><min>0.120</min><max>3.5</max><resolution>0.015</resolution></range>
                <noise><type>gaussian</type><mean>0.0</mean><stddev>0.01</stddev></noise>
              </ray>
            </sensor>
          </gazebo>
          <gazebo reference="imu_link"><sensor type="imu" name="imu"/></gazebo>
          <gazebo reference="front_laser">
            <sensor type="gpu_lidar" name="sick"><lidar><scan><horizontal>
              <samples>720</samples><min_angle>-2.35</min_angle><max_angle>2.35</max_angle>
            </horizontal></scan></lidar></sensor>
          </gazebo>
        </robot>"#;
        let sensors = ray_sensors(text);
        assert_eq!(sensors.len(), 2, "{sensors:?}");
        assert_eq!(
            sensors[0],
            RaySensor {
                link: "base_scan".into(),
                samples: Some(360),
                angle_min: Some(0.0),
                angle_max: Some(6.1),
                range_min: Some(0.12),
                range_max: Some(3.5),
                rate_hz: Some(5.0),
                noise_sigma_m: Some(0.01),
            }
        );
        assert_eq!(sensors[1].link, "front_laser");
        assert_eq!(sensors[1].samples, Some(720));
        assert_eq!(sensors[1].range_max, None);
    }
}
