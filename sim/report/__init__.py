"""What the runs mean: metrics and the claims C1–C5 (``metrics``, ``claims``), the runs read back (``results``),
the summary, Figs. 3–7 and the HTML report (``summary``, ``figures``, ``html`` on ``html_page``), the animation
(``animation``, drawn by ``animation_scene``), tied together by ``build`` (``python -m sim report``)."""
