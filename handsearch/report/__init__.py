"""Layer 5, reports: ranked tables, the HTML report, drawings of hands and of graphs, and
derivations rendered as text, Markdown or LaTeX.  Writers only: they take results and
tables and compute nothing of the analysis.  May import the layers below (core … analysis).
"""
