# pwdsim's general bank of follow-up questions, by difficulty (docs/robot.md).
# easy: yes/no or one word about now; moderate: a short recall or a choice; difficult: an
# open question about the past that asks for a story.
# A person's own topics go in a file of the same form (`person:` and `questions:`), given
# with --questions; the robot draws from all the files it is given.
name: general
questions:
  - {difficulty: easy, topic: today, text: "Did you enjoy your breakfast?"}
  - {difficulty: easy, topic: today, text: "Is it warm enough for you in here?"}
  - {difficulty: easy, topic: today, text: "Would you like a cup of tea?"}
  - {difficulty: easy, topic: music, text: "Do you like this song?"}
  - {difficulty: easy, topic: weather, text: "Is it sunny outside today?"}
  - {difficulty: easy, topic: family, text: "Did someone visit you this week?"}
  - {difficulty: moderate, topic: today, text: "What did you have for lunch?"}
  - {difficulty: moderate, topic: music, text: "Which song would you like to hear next?"}
  - {difficulty: moderate, topic: weather, text: "Do you prefer summer or winter?"}
  - {difficulty: moderate, topic: family, text: "Who came to see you last?"}
  - {difficulty: moderate, topic: hobbies, text: "What do you like to do in the afternoon?"}
  - {difficulty: moderate, topic: food, text: "What is your favourite meal?"}
  - {difficulty: difficult, topic: childhood, text: "Where did you grow up, and what was it like?"}
  - {difficulty: difficult, topic: work, text: "What work did you do, and what did you like about it?"}
  - {difficulty: difficult, topic: family, text: "How did you meet your husband or wife?"}
  - {difficulty: difficult, topic: music, text: "Which songs did you dance to when you were young?"}
  - {difficulty: difficult, topic: travel, text: "Tell me about a trip you remember well."}
  - {difficulty: difficult, topic: food, text: "Who taught you to cook, and what did you make?"}
