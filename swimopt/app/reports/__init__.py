"""Reports: the one writer (:mod:`.writer`), the Floquet report (:mod:`.floquet`) and the
identification report (:mod:`.identify`)."""
