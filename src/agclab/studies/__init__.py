"""The study kit on which agclab's studies are declared (:mod:`agclab.studies.kit`,
:mod:`agclab.studies.report`, :mod:`agclab.studies.schema`, :mod:`agclab.studies.findings`).

``agclab reproduce`` (:mod:`agclab.reproduce`), ``agclab catalogue-study``
(:mod:`agclab.catalogue`) and the other studies are declarations on it: configurations,
findings and a report.
"""
