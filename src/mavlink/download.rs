//! Reading a mission or a fence off the vehicle: the MAVLink mission protocol's download.
//! MISSION_REQUEST_LIST is answered by MISSION_COUNT; each item is asked for with
//! MISSION_REQUEST_INT and comes as MISSION_ITEM_INT; a MISSION_ACK ends it. An unanswered
//! request is sent again every `RETRY`; a vehicle that never answers the list has none.

use std::time::{Duration, Instant};

use mavlink::dialects::common::{self as mav, MavMessage, MavMissionType};

const RETRY: Duration = Duration::from_millis(500);
/// List requests before a silent vehicle is taken to have no items of this type.
const LIST_TRIES: u32 = 10;

pub struct Download {
    kind: MavMissionType,
    pub items: Vec<mav::MISSION_ITEM_INT_DATA>,
    count: Option<u16>,
    done: bool,
    sent: Option<Instant>,
    tries: u32,
}

impl Download {
    pub fn new(kind: MavMissionType) -> Self {
        Download { kind, items: Vec::new(), count: None, done: false, sent: None, tries: 0 }
    }

    pub fn done(&self) -> bool {
        self.done
    }

    pub fn kind(&self) -> MavMissionType {
        self.kind
    }

    /// Sends nothing before `at`.
    pub fn defer(&mut self, at: Instant) {
        self.sent = Some(at - RETRY);
    }

    /// The request due now, if one is: the list until the count comes, then the next item.
    pub fn poll(&mut self, now: Instant, target: u8) -> Option<MavMessage> {
        if self.done || self.sent.is_some_and(|at| now.duration_since(at) < RETRY) {
            return None;
        }
        self.sent = Some(now);
        if self.count.is_none() {
            self.tries += 1;
            if self.tries > LIST_TRIES {
                tracing::warn!("the vehicle does not answer MISSION_REQUEST_LIST ({:?}): taken as empty", self.kind);
                self.done = true;
                return None;
            }
            return Some(MavMessage::MISSION_REQUEST_LIST(mav::MISSION_REQUEST_LIST_DATA {
                target_system: target,
                target_component: 1,
                mission_type: self.kind,
            }));
        }
        Some(self.request(target))
    }

    fn request(&self, target: u8) -> MavMessage {
        MavMessage::MISSION_REQUEST_INT(mav::MISSION_REQUEST_INT_DATA {
            seq: self.items.len() as u16,
            target_system: target,
            target_component: 1,
            mission_type: self.kind,
        })
    }

    /// Takes the vehicle's answer, if it is one for this download; returns what to send at once.
    pub fn take(&mut self, m: &MavMessage, target: u8) -> Option<MavMessage> {
        if self.done {
            return None;
        }
        match m {
            MavMessage::MISSION_COUNT(c) if c.mission_type == self.kind && self.count.is_none() => {
                self.count = Some(c.count);
                self.sent = Some(Instant::now());
                if c.count == 0 {
                    return Some(self.finish(target));
                }
                Some(self.request(target))
            }
            MavMessage::MISSION_ITEM_INT(item)
                if item.mission_type == self.kind && item.seq as usize == self.items.len() && self.count.is_some() =>
            {
                self.items.push(item.clone());
                self.sent = Some(Instant::now());
                if self.items.len() == self.count.unwrap_or(0) as usize {
                    return Some(self.finish(target));
                }
                Some(self.request(target))
            }
            _ => None,
        }
    }

    fn finish(&mut self, target: u8) -> MavMessage {
        self.done = true;
        MavMessage::MISSION_ACK(mav::MISSION_ACK_DATA {
            target_system: target,
            target_component: 1,
            mavtype: mav::MavMissionResult::MAV_MISSION_ACCEPTED,
            mission_type: self.kind,
            ..Default::default()
        })
    }
}
