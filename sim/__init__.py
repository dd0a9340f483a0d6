"""Plant side of the X8 funnel-MRAC co-simulation: the exudyn multibody model of the X8 and its slung ball."""
