"""Reports: a document builder, renderers registered by result kind, figures by domain."""
