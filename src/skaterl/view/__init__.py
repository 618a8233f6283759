"""Pictures and videos: headless rendering (`render`), a policy filmed or in the viewer
(`play`) and the stand-on-the-board demo (`demo`)."""
