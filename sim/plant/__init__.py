"""The vehicle being flown: its airframe file (``airframe``, checked by ``funnel-mrac``), the physical parameters
taken from it (``vehicle``) and the exudyn multibody model that a master steps (``exudyn_plant``)."""
