"""Studies of a run beyond the paper's report: which term drives a motor dip (``dip``) and the attitude loop's
delay margin (``delay_margin``)."""
