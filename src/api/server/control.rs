//! Control ownership: at most one client commands the rig at a time.

use std::sync::{Mutex, MutexGuard};

use crate::api::backend::ClientInfo;
use crate::api::protocol::ControlInfo;

/// Who holds control. A plain mutex: it lives on the tokio side only, and every critical
/// section is a few comparisons.
#[derive(Debug, Default)]
pub(super) struct Control {
    holder: Mutex<Option<ClientInfo>>,
}

impl Control {
    fn lock(&self) -> MutexGuard<'_, Option<ClientInfo>> {
        // A panic while holding this lock cannot leave the Option half-written.
        self.holder.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The current holder.
    pub(super) fn holder(&self) -> Option<ClientInfo> {
        self.lock().clone()
    }

    /// Control as seen by client `client_id`.
    pub(super) fn info_for(&self, client_id: u64) -> ControlInfo {
        let holder = self.holder();
        let you = holder.as_ref().is_some_and(|h| h.client_id == client_id);
        ControlInfo { holder, you }
    }

    /// Gives control to `client` unless another client holds it; returns that holder then.
    /// Used by `take_control` and, implicitly, by every request that needs control. `Ok(true)`
    /// if control was free and is now `client`'s, `Ok(false)` if `client` held it already.
    pub(super) fn acquire(&self, client: &ClientInfo) -> Result<bool, ClientInfo> {
        let mut h = self.lock();
        match h.as_ref() {
            Some(other) if other.client_id != client.client_id => Err(other.clone()),
            Some(_) => Ok(false),
            None => {
                *h = Some(client.clone());
                Ok(true)
            }
        }
    }

    /// Releases control if `client_id` holds it; returns whether it did.
    pub(super) fn release(&self, client_id: u64) -> bool {
        let mut h = self.lock();
        if h.as_ref().is_some_and(|c| c.client_id == client_id) {
            *h = None;
            true
        } else {
            false
        }
    }

    /// Refreshes the holder's record after its `hello` (new name).
    pub(super) fn update(&self, client: &ClientInfo) {
        let mut h = self.lock();
        if let Some(c) = h.as_mut()
            && c.client_id == client.client_id
        {
            *c = client.clone();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn client(id: u64) -> ClientInfo {
        ClientInfo {
            client_id: id,
            name: format!("c{id}"),
            uid: None,
            pid: None,
        }
    }

    #[test]
    fn one_holder_at_a_time_and_only_the_holder_releases() {
        let c = Control::default();
        assert_eq!(c.acquire(&client(1)), Ok(true));
        assert_eq!(c.acquire(&client(1)), Ok(false), "re-taking is idempotent");
        assert_eq!(c.acquire(&client(2)).unwrap_err().client_id, 1);
        assert!(!c.release(2));
        assert!(c.info_for(1).you && !c.info_for(2).you);
        assert!(c.release(1));
        assert_eq!(c.holder(), None);
        assert_eq!(c.acquire(&client(2)), Ok(true));
    }
}
