# A person's own topics (an example): give it with --questions beside the general bank.
person: mrs-k
questions:
  - {difficulty: easy, topic: your garden, text: "Are the roses out in your garden?"}
  - {difficulty: easy, topic: your daughter Anna, text: "Did Anna call you today?"}
  - {difficulty: moderate, topic: your garden, text: "What did you plant in your garden this year?"}
  - {difficulty: moderate, topic: your daughter Anna, text: "What does Anna do for work?"}
  - {difficulty: difficult, topic: your garden, text: "How did you start gardening, all those years ago?"}
  - {difficulty: difficult, topic: your daughter Anna, text: "What was Anna like as a little girl?"}
