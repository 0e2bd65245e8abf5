"""Stage 4, reports: what a person reads. Pure functions returning rich renderables, JSON
documents and matplotlib figures; nothing here prints or writes a file except ``figures``'
``save_figure``. ``profiles`` shows profiles and validation, ``runs`` training and the exact
optimum, ``compare`` learners side by side, ``results`` the rerun report and progress bars,
``figures`` and ``figures_compare`` the plots.
"""
